//! The vehicle files shipped in `vehicles/`, embedded in the binary so a
//! world anywhere can say `Rigid(vehicle: "crazyflie")`.

/// A shipped vehicle: its name (the file stem) and its file's text.
#[derive(Debug, Clone, Copy)]
pub struct Builtin {
    pub name: &'static str,
    pub source: &'static str,
}

/// Every shipped vehicle, by name.
pub const BUILTINS: &[Builtin] = &[
    Builtin {
        name: "crazyflie",
        source: include_str!("../../vehicles/crazyflie.ron"),
    },
    Builtin {
        name: "x500",
        source: include_str!("../../vehicles/x500.ron"),
    },
];

/// The shipped vehicle called `name`.
pub fn find(name: &str) -> Option<&'static Builtin> {
    BUILTINS.iter().find(|b| b.name == name)
}

/// A `vehicle:` value is a name when it is a bare identifier (no path
/// separator, no `.ron`); anything else is a path to a vehicle file.
pub fn is_name(vehicle: &str) -> bool {
    !vehicle.is_empty()
        && !vehicle.ends_with(".ron")
        && vehicle
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

/// The path a built-in vehicle is reported under (messages, manifests).
pub fn display_path(name: &str) -> std::path::PathBuf {
    std::path::PathBuf::from(format!("<built-in>/vehicles/{name}.ron"))
}

impl Builtin {
    /// The file's leading comment (its sources), without the `//`.
    pub fn header(&self) -> Vec<&'static str> {
        self.source
            .lines()
            .take_while(|l| l.trim_start().starts_with("//"))
            .map(|l| l.trim_start().trim_start_matches('/').trim())
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_is_a_valid_vehicle_named_like_its_file() {
        for b in BUILTINS {
            let v = crate::vehicle::params::parse_vehicle(&display_path(b.name), b.source)
                .unwrap_or_else(|e| panic!("{}: {e}", b.name));
            assert!(v.thrust_to_weight() > 1.0);
            assert!(!b.header().is_empty(), "{} cites no source", b.name);
        }
        assert_eq!(
            BUILTINS.len(),
            std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/vehicles"))
                .unwrap()
                .count()
        );
    }

    #[test]
    fn names_and_paths_are_told_apart() {
        assert!(is_name("crazyflie") && is_name("x500") && is_name("my-quad_2"));
        for p in ["../vehicles/crazyflie.ron", "crazyflie.ron", "v/x", "", "a b"] {
            assert!(!is_name(p), "{p}");
        }
    }
}
