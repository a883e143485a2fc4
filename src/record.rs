//! The recorded trajectory and its CSV form.
//!
//! CSV contract: header `t,target_x,target_y,target_z,r0_x,r0_y,r0_z,r1_x,…,gamma`,
//! one row every `record.every` seconds plus the final state, full f64
//! precision (shortest round-trip text). Without a target its three cells
//! are empty. With `record.attitude` per-robot columns are appended after
//! `gamma`: `r{i}_qw,r{i}_qx,r{i}_qy,r{i}_qz,r{i}_wx,r{i}_wy,r{i}_wz,
//! r{i}_f1..r{i}_f4,r{i}_cmd_x,r{i}_cmd_y,r{i}_cmd_z`. With `record.aero`
//! seven more per robot follow those: `r{i}_dw_fx,r{i}_dw_fy,r{i}_dw_fz`
//! (downwash force, N, world), `r{i}_dw_f` (its magnitude, N) and
//! `r{i}_wind_fx,r{i}_wind_fy,r{i}_wind_fz` (wind force through drag, N).

use crate::agent::Agent;
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};
use std::fmt::Write as _;
use std::hash::Hasher as _;

/// Attitude-level state of one rigid robot at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotAttitude {
    /// Body → world quaternion (w, x, y, z).
    pub quaternion: [f64; 4],
    /// Body rates (rad/s, body frame).
    pub omega_b: Vector3<f64>,
    /// Actual (lagged) rotor thrusts (N).
    pub rotor_thrusts: [f64; 4],
    /// Commanded velocity (m/s, world).
    pub vel_cmd: Vector3<f64>,
}

impl RobotAttitude {
    /// Angular velocity in the world frame (rad/s): the body rates rotated
    /// by the recorded attitude.
    pub fn omega_world(&self) -> Vector3<f64> {
        let [w, x, y, z] = self.quaternion;
        UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)) * self.omega_b
    }
}

/// Aerodynamic forces on one rigid robot (N, world), as applied in the
/// step that ended at the row's time (zero in the row at t = 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotAero {
    pub downwash: Vector3<f64>,
    pub wind: Vector3<f64>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub t: f64,
    pub target: Option<Vector3<f64>>,
    pub robots: Vec<Vector3<f64>>,
    /// Cost (2) at this instant, with the minimising R.
    pub gamma: f64,
    /// That minimising R (not in the CSV; for analysis and tests).
    pub rotation: Matrix3<f64>,
    pub attitude: Option<Vec<RobotAttitude>>,
    /// What the replay page and the figures draw beside the row; never in
    /// the CSV or the hash, so their contracts stay as they were.
    pub view: RowView,
    pub aero: Option<Vec<RobotAero>>,
}

/// Per-row extras for the replay and the figures, kept only by a recorder
/// that asks for them ([`Recorder::wants_view`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RowView {
    /// Attitude of every robot (Rigid), whether or not the CSV records it.
    pub attitude: Option<Vec<RobotAttitude>>,
    /// Each robot's gain K_i in force (1/s), when avoidance is on.
    pub gains: Option<Vec<f64>>,
}

/// A moment the replay highlights: a counted contact, or a pair that
/// became predicted to collide by (20).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewEvent {
    /// When it was seen (s): the contact's state, or the prediction's update.
    pub t: f64,
    pub a: Agent,
    pub b: Agent,
    /// `None` for a contact; for a prediction, its predicted time of
    /// contact t* (s), itself `None` when only asymptotic.
    pub predicted: Option<Option<f64>>,
}

/// Events a run keeps for its replay at most (the summary counts them all).
pub const MAX_VIEW_EVENTS: usize = 10_000;

#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trajectory {
    pub rows: Vec<Row>,
}

/// FNV-1a over the little-endian bits of every recorded value, row by row,
/// so the hash is the same on every platform for the same numbers.
#[derive(Default)]
pub struct RowHasher(fnv::FnvHasher);

impl RowHasher {
    pub fn add(&mut self, row: &Row) {
        let h = &mut self.0;
        let mut put = |x: f64| h.write(&x.to_bits().to_le_bytes());
        put(row.t);
        row.target.iter().flat_map(|p| p.iter()).for_each(|x| put(*x));
        row.robots.iter().flat_map(|p| p.iter()).for_each(|x| put(*x));
        put(row.gamma);
        for a in row.attitude.iter().flatten() {
            a.quaternion
                .iter()
                .chain(a.omega_b.iter())
                .chain(&a.rotor_thrusts)
                .chain(a.vel_cmd.iter())
                .for_each(|x| put(*x));
        }
        for a in row.aero.iter().flatten() {
            a.downwash.iter().chain(a.wind.iter()).for_each(|x| put(*x));
        }
    }

    pub fn finish(&self) -> u64 {
        self.0.finish()
    }
}

/// The CSV header for rows like `first`.
pub fn csv_header(first: &Row) -> String {
    csv_header_for(first.robots.len(), first.attitude.is_some(), first.aero.is_some())
}

/// The CSV header for `n` robots, with the attitude and aero columns or not.
pub fn csv_header_for(n: usize, attitude: bool, aero: bool) -> String {
    let mut s = String::new();
    s.push_str("t,target_x,target_y,target_z");
    for i in 0..n {
        let _ = write!(s, ",r{i}_x,r{i}_y,r{i}_z");
    }
    s.push_str(",gamma");
    if attitude {
        for i in 0..n {
            let _ = write!(
                s,
                ",r{i}_qw,r{i}_qx,r{i}_qy,r{i}_qz,r{i}_wx,r{i}_wy,r{i}_wz,r{i}_f1,r{i}_f2,r{i}_f3,r{i}_f4,r{i}_cmd_x,r{i}_cmd_y,r{i}_cmd_z"
            );
        }
    }
    if aero {
        for i in 0..n {
            let _ = write!(
                s,
                ",r{i}_dw_fx,r{i}_dw_fy,r{i}_dw_fz,r{i}_dw_f,r{i}_wind_fx,r{i}_wind_fy,r{i}_wind_fz"
            );
        }
    }
    s.push('\n');
    s
}

/// One CSV line (full precision, shortest round-trip text), appended to `s`.
pub fn csv_row(row: &Row, s: &mut String) {
    let _ = write!(s, "{}", row.t);
    match row.target {
        Some(p) => {
            let _ = write!(s, ",{},{},{}", p.x, p.y, p.z);
        }
        None => s.push_str(",,,"),
    }
    for p in &row.robots {
        let _ = write!(s, ",{},{},{}", p.x, p.y, p.z);
    }
    let _ = write!(s, ",{}", row.gamma);
    for a in row.attitude.iter().flatten() {
        let [w, x, y, z] = a.quaternion;
        let [f1, f2, f3, f4] = a.rotor_thrusts;
        let _ = write!(
            s,
            ",{w},{x},{y},{z},{},{},{},{f1},{f2},{f3},{f4},{},{},{}",
            a.omega_b.x, a.omega_b.y, a.omega_b.z, a.vel_cmd.x, a.vel_cmd.y, a.vel_cmd.z
        );
    }
    for a in row.aero.iter().flatten() {
        let (d, w) = (a.downwash, a.wind);
        let _ = write!(s, ",{},{},{},{},{},{},{}", d.x, d.y, d.z, d.norm(), w.x, w.y, w.z);
    }
    s.push('\n');
}

impl Trajectory {
    /// The hash of every row (see [`RowHasher`]).
    pub fn state_hash(&self) -> u64 {
        let mut h = RowHasher::default();
        self.rows.iter().for_each(|r| h.add(r));
        h.finish()
    }

    pub fn to_csv(&self) -> String {
        let mut s = String::new();
        let Some(first) = self.rows.first() else { return s };
        s.push_str(&csv_header(first));
        for row in &self.rows {
            csv_row(row, &mut s);
        }
        s
    }
}

/// Rows the figures draw at most (evenly thinned, last row kept).
pub const MAX_FIGURE_ROWS: usize = 2000;

/// Robot-rows (one robot's position and view in one row, ≈ 136 bytes with
/// attitude) the figures' rows hold at most: 2^19 ≈ 71 MB. A swarm keeps
/// fewer rows (1,024 at 512 robots, 128 at 4,096), so the memory a run
/// keeps for its figures stops growing with N once N × rows reaches it, up
/// to 8,192 robots; beyond, the 64-row floor holds (2^20 robot-rows, about
/// 143 MB, at 16,384).
pub const MAX_FIGURE_ROBOT_ROWS: usize = 1 << 19;

/// Rows the figures of an `n`-robot run draw at most: [`MAX_FIGURE_ROWS`],
/// fewer for a swarm ([`MAX_FIGURE_ROBOT_ROWS`]), never fewer than 64.
pub fn figure_rows(n: usize) -> usize {
    (MAX_FIGURE_ROBOT_ROWS / n.max(1)).clamp(64, MAX_FIGURE_ROWS)
}

/// The figures keep every `figure_stride`-th of `rows` rows of `robots`
/// robots (plus the last): the one thinning rule of the streamed and the
/// in-memory paths.
pub fn figure_stride(rows: usize, robots: usize) -> usize {
    rows.div_ceil(figure_rows(robots)).max(1)
}

/// Where the rows of a run go. `All` keeps every row in memory (the
/// library default: tests, goldens, the bench). `Streaming` writes each row
/// to `trajectory.csv` as the run goes (buffered) and keeps only the rows
/// the figures draw — every k-th of the `expected` rows, so at most
/// [`figure_rows`], plus the last — so memory stays flat in the run's
/// length and, for swarms, in the number of robots.
pub enum Recorder {
    /// Every row; the flag says whether rows carry their [`RowView`].
    All(Trajectory, RowHasher, bool),
    Streaming(Box<Stream>),
}

pub struct Stream {
    csv: std::io::BufWriter<std::fs::File>,
    line: String,
    error: Option<std::io::Error>,
    stride: usize,
    index: usize,
    kept: Vec<Row>,
    last: Option<Row>,
    hasher: RowHasher,
    /// Written when the run recorded no row, so the file still says what
    /// it would hold.
    empty_header: Option<String>,
}

/// What a recorder leaves: the kept rows, the hash and count of all rows,
/// and the first write error, if any.
pub struct Recorded {
    pub trajectory: Trajectory,
    pub hash: u64,
    pub rows: usize,
    /// Only some rows were kept (the CSV on disk has them all).
    pub thinned: bool,
    pub error: Option<std::io::Error>,
}

impl Recorder {
    pub fn keep_all() -> Self {
        Recorder::All(Trajectory::default(), RowHasher::default(), false)
    }

    /// Every row, each with its [`RowView`] (for writing a replay and the
    /// figures from memory).
    pub fn keep_all_with_view() -> Self {
        Recorder::All(Trajectory::default(), RowHasher::default(), true)
    }

    /// Whether rows should carry a [`RowView`]: only the recorders whose
    /// rows become figures and a replay pay for it.
    pub fn wants_view(&self) -> bool {
        match self {
            Recorder::All(_, _, view) => *view,
            Recorder::Streaming(_) => true,
        }
    }

    /// Streams into `csv`; `expected` rows of `robots` robots make the
    /// figures' stride.
    pub fn streaming(csv: std::fs::File, expected: usize, robots: usize) -> Self {
        Recorder::Streaming(Box::new(Stream {
            csv: std::io::BufWriter::with_capacity(1 << 16, csv),
            line: String::new(),
            error: None,
            stride: figure_stride(expected, robots),
            index: 0,
            kept: Vec::new(),
            last: None,
            hasher: RowHasher::default(),
            empty_header: None,
        }))
    }

    /// A streamed CSV that gets no row still gets `header` (a run that
    /// fails at t = 0 leaves a file with its columns, never 0 bytes).
    pub fn header_when_empty(mut self, header: String) -> Self {
        if let Recorder::Streaming(s) = &mut self {
            s.empty_header = Some(header);
        }
        self
    }

    pub fn push(&mut self, row: Row) {
        match self {
            Recorder::All(t, h, _) => {
                h.add(&row);
                t.rows.push(row);
            }
            Recorder::Streaming(s) => {
                use std::io::Write as _;
                s.hasher.add(&row);
                s.line.clear();
                if s.index == 0 {
                    s.line.push_str(&csv_header(&row));
                }
                csv_row(&row, &mut s.line);
                if s.error.is_none() {
                    if let Err(e) = s.csv.write_all(s.line.as_bytes()) {
                        s.error = Some(e);
                    }
                }
                if s.index % s.stride == 0 {
                    s.kept.push(row);
                    s.last = None;
                } else {
                    s.last = Some(row);
                }
                s.index += 1;
            }
        }
    }

    /// The time of the last row pushed.
    pub fn finish(self) -> Recorded {
        match self {
            Recorder::All(t, h, _) => Recorded {
                rows: t.rows.len(),
                hash: h.finish(),
                trajectory: t,
                thinned: false,
                error: None,
            },
            Recorder::Streaming(s) => {
                use std::io::Write as _;
                let mut s = *s;
                let mut error = s.error.take();
                if let (0, None, Some(h)) = (s.index, &error, &s.empty_header) {
                    error = s.csv.write_all(h.as_bytes()).err();
                }
                if error.is_none() {
                    error = s.csv.flush().and_then(|_| s.csv.get_ref().sync_all()).err();
                }
                let mut kept = s.kept;
                kept.extend(s.last);
                Recorded {
                    thinned: s.stride > 1,
                    trajectory: Trajectory { rows: kept },
                    hash: s.hasher.finish(),
                    rows: s.index,
                    error,
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn body_rates_rotate_into_the_world_frame() {
        // Body → world: 90° about world x, so body y points along world z.
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let a = RobotAttitude {
            quaternion: [h, h, 0.0, 0.0],
            omega_b: Vector3::new(0.0, 2.0, 0.0),
            rotor_thrusts: [0.0; 4],
            vel_cmd: Vector3::zeros(),
        };
        assert!(
            (a.omega_world() - Vector3::new(0.0, 0.0, 2.0)).norm() < 1e-12,
            "{}",
            a.omega_world()
        );
    }

    fn att(k: f64) -> RobotAttitude {
        RobotAttitude {
            quaternion: [1.0, 0.0, 0.0, k],
            omega_b: Vector3::new(0.5, -0.25, k),
            rotor_thrusts: [0.1, 0.2, 0.3, k],
            vel_cmd: Vector3::new(2.0, 0.0, -k),
        }
    }

    fn row(t: f64, target: Option<Vector3<f64>>, robots: Vec<Vector3<f64>>, gamma: f64) -> Row {
        Row {
            t,
            target,
            robots,
            gamma,
            rotation: Matrix3::identity(),
            attitude: None,
            view: RowView::default(),
            aero: None,
        }
    }

    /// The CSV contract written out by hand (module docs): header, full
    /// precision cells, empty target cells, attitude and aero columns
    /// (with the downwash magnitude, |(3, 4, 0)| = 5).
    #[test]
    fn csv_of_a_hand_built_trajectory() {
        let empty = Trajectory::default();
        assert_eq!(empty.to_csv(), "");
        let plain = Trajectory {
            rows: vec![
                row(
                    0.0,
                    Some(Vector3::new(1.0, 2.0, 3.0)),
                    vec![Vector3::new(0.1, -0.5, 2.0)],
                    7.25,
                ),
                row(0.1, None, vec![Vector3::new(1e-9, 4.0, -3.5)], 0.0),
            ],
        };
        assert_eq!(
            plain.to_csv(),
            "t,target_x,target_y,target_z,r0_x,r0_y,r0_z,gamma\n\
             0,1,2,3,0.1,-0.5,2,7.25\n\
             0.1,,,,0.000000001,4,-3.5,0\n"
        );
        let mut r = row(
            0.5,
            None,
            vec![Vector3::new(1.0, 0.0, 0.0), Vector3::new(0.0, 1.0, 0.0)],
            1.5,
        );
        r.attitude = Some(vec![att(0.0), att(1.0)]);
        r.aero = Some(vec![
            RobotAero {
                downwash: Vector3::new(3.0, 4.0, 0.0),
                wind: Vector3::new(0.0, 0.0, -1.0),
            },
            RobotAero {
                downwash: Vector3::zeros(),
                wind: Vector3::new(0.5, 0.0, 0.0),
            },
        ]);
        let full = Trajectory { rows: vec![r] };
        let mut want = String::from("t,target_x,target_y,target_z,r0_x,r0_y,r0_z,r1_x,r1_y,r1_z,gamma");
        for i in 0..2 {
            want += &format!(
                ",r{i}_qw,r{i}_qx,r{i}_qy,r{i}_qz,r{i}_wx,r{i}_wy,r{i}_wz,r{i}_f1,r{i}_f2,r{i}_f3,r{i}_f4,r{i}_cmd_x,r{i}_cmd_y,r{i}_cmd_z"
            );
        }
        for i in 0..2 {
            want += &format!(",r{i}_dw_fx,r{i}_dw_fy,r{i}_dw_fz,r{i}_dw_f,r{i}_wind_fx,r{i}_wind_fy,r{i}_wind_fz");
        }
        want += "\n0.5,,,,1,0,0,0,1,0,1.5";
        want += ",1,0,0,0,0.5,-0.25,0,0.1,0.2,0.3,0,2,0,-0";
        want += ",1,0,0,1,0.5,-0.25,1,0.1,0.2,0.3,1,2,0,-1";
        want += ",3,4,0,5,0,0,-1";
        want += ",0,0,0,0,0.5,0,0\n";
        assert_eq!(full.to_csv(), want);
        assert_eq!(
            csv_header_for(2, true, true),
            want.lines().next().unwrap().to_string() + "\n"
        );
    }

    /// FNV-1a (64-bit: offset basis 0xcbf29ce484222325, prime 0x100000001b3)
    /// written out here over the documented order of the values.
    fn fnv1a(values: &[f64]) -> u64 {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for v in values {
            for b in v.to_bits().to_le_bytes() {
                h ^= u64::from(b);
                h = h.wrapping_mul(0x0100_0000_01b3);
            }
        }
        h
    }

    #[test]
    fn state_hash_is_fnv1a_of_every_recorded_value() {
        let a = row(
            0.0,
            Some(Vector3::new(1.0, 2.0, 3.0)),
            vec![Vector3::new(0.1, -0.5, 2.0)],
            7.25,
        );
        let mut b = row(0.1, None, vec![Vector3::new(1e-9, 4.0, -3.5)], 0.0);
        b.attitude = Some(vec![att(2.0)]);
        b.aero = Some(vec![RobotAero {
            downwash: Vector3::new(3.0, 4.0, 0.0),
            wind: Vector3::new(0.0, 0.0, -1.0),
        }]);
        let t = Trajectory { rows: vec![a, b] };
        let want = fnv1a(&[
            0.0, 1.0, 2.0, 3.0, 0.1, -0.5, 2.0, 7.25, // row 0
            0.1, 1e-9, 4.0, -3.5, 0.0, // row 1, no target
            1.0, 0.0, 0.0, 2.0, 0.5, -0.25, 2.0, 0.1, 0.2, 0.3, 2.0, 2.0, 0.0, -2.0, // attitude
            3.0, 4.0, 0.0, 0.0, 0.0, -1.0, // aero (no magnitude)
        ]);
        assert_eq!(t.state_hash(), want);
        assert_eq!(Trajectory::default().state_hash(), fnv1a(&[]));
        let mut rec = Recorder::keep_all();
        t.rows.iter().for_each(|r| rec.push(r.clone()));
        let done = rec.finish();
        assert_eq!((done.hash, done.rows, done.thinned), (want, 2, false));
        assert_eq!(done.trajectory, t);
    }

    /// Closed forms of the figures' row budget: 2^19 robot-rows, clamped
    /// to [64, 2000] rows.
    #[test]
    fn figure_rows_and_stride_closed_forms() {
        assert_eq!(MAX_FIGURE_ROBOT_ROWS, 524_288);
        for (n, rows) in [
            (0, 2000),
            (1, 2000),
            (262, 2000),
            (300, 1747),
            (512, 1024),
            (4096, 128),
            (16_384, 64),
        ] {
            assert_eq!(figure_rows(n), rows, "{n} robots");
        }
        for (rows, robots, stride) in [(0, 1, 1), (2000, 1, 1), (2001, 1, 2), (4001, 1, 3), (1025, 512, 2)] {
            assert_eq!(figure_stride(rows, robots), stride, "{rows} rows of {robots}");
        }
    }

    #[test]
    fn recorders_want_the_view_only_when_asked() {
        assert!(!Recorder::keep_all().wants_view());
        assert!(Recorder::keep_all_with_view().wants_view());
        let dir = tempfile::tempdir().unwrap();
        let f = std::fs::File::create(dir.path().join("t.csv")).unwrap();
        assert!(Recorder::streaming(f, 10, 1).wants_view());
    }

    /// A stream of 8 rows expected to be 4001 (stride ⌈4001/2000⌉ = 3)
    /// keeps rows 0, 3, 6 and the last (7), writes every row to the file
    /// exactly as `to_csv`, and hashes all of them.
    #[test]
    fn streaming_writes_every_row_and_keeps_every_stride_th() {
        let rows: Vec<Row> = (0..8)
            .map(|i| {
                row(
                    f64::from(i) * 0.1,
                    None,
                    vec![Vector3::new(f64::from(i), 0.0, 1.0)],
                    0.5,
                )
            })
            .collect();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        let mut rec = Recorder::streaming(std::fs::File::create(&path).unwrap(), 4001, 1);
        rows.iter().for_each(|r| rec.push(r.clone()));
        let done = rec.finish();
        assert!(done.error.is_none());
        let all = Trajectory { rows: rows.clone() };
        assert_eq!(std::fs::read_to_string(&path).unwrap(), all.to_csv());
        assert_eq!((done.hash, done.rows, done.thinned), (all.state_hash(), 8, true));
        let kept: Vec<f64> = done.trajectory.rows.iter().map(|r| r.robots[0].x).collect();
        assert_eq!(kept, [0.0, 3.0, 6.0, 7.0]);
        // Seven rows: row 6 is both a stride row and the last, kept once.
        let path7 = dir.path().join("t7.csv");
        let mut rec = Recorder::streaming(std::fs::File::create(&path7).unwrap(), 4001, 1);
        rows[..7].iter().for_each(|r| rec.push(r.clone()));
        let kept: Vec<f64> = rec.finish().trajectory.rows.iter().map(|r| r.robots[0].x).collect();
        assert_eq!(kept, [0.0, 3.0, 6.0]);
        // Stride 1 (2000 expected rows): nothing thinned.
        let path1 = dir.path().join("t1.csv");
        let mut rec = Recorder::streaming(std::fs::File::create(&path1).unwrap(), 2000, 1);
        rows.iter().for_each(|r| rec.push(r.clone()));
        let done = rec.finish();
        assert_eq!((done.trajectory.rows.len(), done.thinned), (8, false));
    }

    #[test]
    fn an_empty_stream_still_writes_its_header() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        let header = csv_header_for(1, false, false);
        let rec = Recorder::streaming(std::fs::File::create(&path).unwrap(), 10, 1).header_when_empty(header.clone());
        let done = rec.finish();
        assert!(done.error.is_none());
        assert_eq!(done.rows, 0);
        assert_eq!(std::fs::read_to_string(&path).unwrap(), header);
        // Without the header the file stays empty; with rows it is written once.
        let bare = dir.path().join("bare.csv");
        Recorder::streaming(std::fs::File::create(&bare).unwrap(), 10, 1).finish();
        assert_eq!(std::fs::read_to_string(&bare).unwrap(), "");
        let one = dir.path().join("one.csv");
        let mut rec =
            Recorder::streaming(std::fs::File::create(&one).unwrap(), 10, 1).header_when_empty(header.clone());
        let r = row(0.0, None, vec![Vector3::new(1.0, 2.0, 3.0)], 0.0);
        rec.push(r.clone());
        rec.finish();
        assert_eq!(
            std::fs::read_to_string(&one).unwrap(),
            Trajectory { rows: vec![r] }.to_csv()
        );
    }
}
