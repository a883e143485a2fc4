//! Desired formation shapes → offsets c_i: the desired position of each
//! robot relative to the target (so at convergence q_i − q_N = R c_i).

use nalgebra::Vector3;

/// A desired shape, in SI units. Built-in shapes are centred on the origin,
/// so their offsets sum to zero and the target sits at their centroid.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// The 6 vertices (±r, 0, 0), (0, ±r, 0), (0, 0, ±r).
    Octahedron { radius: f64 },
    /// The 8 vertices (±e/2, ±e/2, ±e/2).
    Cube { edge: f64 },
    /// `count` robots evenly spaced along x from −length/2 to +length/2.
    Line { length: f64, count: usize },
    /// 4 vertices of a regular tetrahedron on a sphere of `radius`.
    Tetrahedron { radius: f64 },
    /// 12 vertices of a regular icosahedron on a sphere of `radius`.
    Icosahedron { radius: f64 },
    /// `count` robots evenly spaced on a circle of `radius` in the xy plane.
    Ring { radius: f64, count: usize },
    /// Explicit offsets.
    Offsets(Vec<Vector3<f64>>),
}

impl Shape {
    /// The offsets c_i, one per robot.
    pub fn offsets(&self) -> Vec<Vector3<f64>> {
        match self {
            Shape::Octahedron { radius: r } => vec![
                Vector3::new(*r, 0.0, 0.0),
                Vector3::new(-r, 0.0, 0.0),
                Vector3::new(0.0, *r, 0.0),
                Vector3::new(0.0, -r, 0.0),
                Vector3::new(0.0, 0.0, *r),
                Vector3::new(0.0, 0.0, -r),
            ],
            Shape::Cube { edge } => {
                let h = edge / 2.0;
                let mut v = Vec::with_capacity(8);
                for sx in [-h, h] {
                    for sy in [-h, h] {
                        for sz in [-h, h] {
                            v.push(Vector3::new(sx, sy, sz));
                        }
                    }
                }
                v
            }
            Shape::Line { length, count } => {
                if *count <= 1 {
                    return vec![Vector3::zeros(); *count];
                }
                let step = length / (*count - 1) as f64;
                (0..*count)
                    .map(|k| Vector3::new(-length / 2.0 + step * k as f64, 0.0, 0.0))
                    .collect()
            }
            Shape::Tetrahedron { radius } => {
                let s = radius / 3f64.sqrt();
                [(1.0, 1.0, 1.0), (1.0, -1.0, -1.0), (-1.0, 1.0, -1.0), (-1.0, -1.0, 1.0)]
                    .iter()
                    .map(|&(x, y, z)| Vector3::new(x, y, z) * s)
                    .collect()
            }
            Shape::Icosahedron { radius } => {
                let phi = (1.0 + 5f64.sqrt()) / 2.0;
                let s = radius / (1.0 + phi * phi).sqrt();
                let mut v = Vec::with_capacity(12);
                for a in [-1.0, 1.0] {
                    for b in [-phi, phi] {
                        v.push(Vector3::new(0.0, a, b) * s);
                        v.push(Vector3::new(a, b, 0.0) * s);
                        v.push(Vector3::new(b, 0.0, a) * s);
                    }
                }
                v
            }
            Shape::Ring { radius, count } => (0..*count)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / *count as f64;
                    Vector3::new(radius * a.cos(), radius * a.sin(), 0.0)
                })
                .collect(),
            Shape::Offsets(v) => v.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn built_in_shapes_are_centred_with_the_stated_size() {
        let shapes = [
            (Shape::Octahedron { radius: 2.0 }, 6, Some(2.0)),
            (Shape::Cube { edge: 2.0 }, 8, Some(3f64.sqrt())),
            (Shape::Line { length: 3.0, count: 4 }, 4, None),
            (Shape::Tetrahedron { radius: 1.5 }, 4, Some(1.5)),
            (Shape::Icosahedron { radius: 1.0 }, 12, Some(1.0)),
            (Shape::Ring { radius: 0.7, count: 5 }, 5, Some(0.7)),
        ];
        for (shape, n, radius) in shapes {
            let o = shape.offsets();
            assert_eq!(o.len(), n, "{shape:?}");
            assert_relative_eq!(o.iter().sum::<Vector3<f64>>().norm(), 0.0, epsilon = 1e-12);
            if let Some(r) = radius {
                for p in &o {
                    assert_relative_eq!(p.norm(), r, epsilon = 1e-12);
                }
            }
        }
        let line = Shape::Line { length: 3.0, count: 4 }.offsets();
        assert_relative_eq!(line[0].x, -1.5);
        assert_relative_eq!(line[3].x, 1.5);
    }

    #[test]
    fn icosahedron_edges_are_equal() {
        let o = Shape::Icosahedron { radius: 1.0 }.offsets();
        let mut d: Vec<f64> = Vec::new();
        for i in 0..12 {
            for j in i + 1..12 {
                d.push((o[i] - o[j]).norm());
            }
        }
        d.sort_by(f64::total_cmp);
        // 30 edges of equal (shortest) length.
        assert_relative_eq!(d[0], d[29], epsilon = 1e-12);
        assert!(d[30] > d[29] + 1e-6);
    }
}
