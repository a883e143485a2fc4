//! A validated suite (`benches/suites/*.ron`, mirror in `config::suite`).
//! Every (family, dynamics, strategy) cell is a world: its scenario is
//! built once, at load, through the same `scenario::world::validate` as a
//! world file — with errors located at the suite entries that set each
//! field — and each trial only replaces the starts. The format is
//! documented in `docs/avoidance.md`.

use crate::config::suite::*;
use crate::config::world::*;
use crate::error::{locate, InputError, Seg, SourceLocation};
use crate::formation::Shape;
use crate::scenario::validate::Locate;
use crate::scenario::{world, Scenario};
use nalgebra::Vector3;
use std::path::Path;

/// Most trials one cell may have (per suite file or `--trials`).
pub const MAX_TRIALS_PER_CELL: usize = 1_000_000;

/// Most trials one suite run may have in all (checked before any is listed).
pub const MAX_TRIALS: usize = 10_000_000;

/// Most cells (families × dynamics × strategies) one suite may have: each
/// is validated as a world at load, before any trial runs.
pub const MAX_CELLS: usize = 10_000;

/// Where trials start from.
#[derive(Debug, Clone, PartialEq)]
pub enum Start {
    Box {
        half_extent: Vector3<f64>,
        min_distance: f64,
    },
    Plane {
        half_extent: [f64; 2],
        min_distance: f64,
    },
    Swap {
        pairs: usize,
        jitter: f64,
    },
}

#[derive(Debug, Clone, PartialEq)]
pub struct Family {
    pub name: String,
    /// The validated c_i (starts are drawn around them).
    pub offsets: Vec<Vector3<f64>>,
    pub start: Start,
}

#[derive(Debug, Clone, PartialEq)]
pub struct DynamicsEntry {
    /// The entry's `label`, by default "integrator" or "rigid".
    pub label: String,
    /// Overrides the suite's trials for this dynamics.
    pub trials: Option<usize>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct StrategyEntry {
    pub label: String,
}

/// A validated suite.
#[derive(Debug, Clone, PartialEq)]
pub struct Suite {
    pub name: String,
    pub seed: u64,
    pub trials: usize,
    pub families: Vec<Family>,
    pub dynamics: Vec<DynamicsEntry>,
    pub strategies: Vec<StrategyEntry>,
    /// One validated scenario per cell, indexed by [`Suite::cell`].
    cells: Vec<Scenario>,
    /// FNV-1a of the suite file's text: shard outputs must agree on it.
    pub source_hash: u64,
}

/// Maps the fields of a cell's world to the suite entries that set them.
struct CellLocator<'a> {
    path: &'a Path,
    source: &'a str,
    family: usize,
    dynamics: usize,
    strategy: usize,
}

impl Locate for CellLocator<'_> {
    fn file(&self) -> &Path {
        self.path
    }

    fn locate(&self, field: &[&str]) -> SourceLocation {
        let (fam, dynm, strat) = (self.family, self.dynamics, self.strategy);
        let (list, index, rest): (&str, usize, &[&str]) = match field {
            ["duration" | "dt" | "control_rate" | "robot_radius", ..] => ("dynamics", dynm, &field[..1]),
            ["sensing", ..] => ("dynamics", dynm, &["noise_std"]),
            ["dynamics", rest @ ..] => ("dynamics", dynm, rest),
            ["aero", ..] => ("dynamics", dynm, field),
            // record.every is the control period.
            ["record", ..] => ("dynamics", dynm, &["control_rate"]),
            ["controller", "gain"] => ("families", fam, &["gain"]),
            ["controller", "law", ..] => ("strategies", strat, &field[1..]),
            ["controller", ..] => ("families", fam, &["target"]),
            ["formation" | "target" | "target_radius", ..] => ("families", fam, field),
            ["robots", ..] => ("families", fam, &["start"]),
            ["avoidance" | "comms", ..] => ("strategies", strat, field),
            _ => ("families", fam, &[]),
        };
        let mut path = vec![Seg::Key(list), Seg::Index(index)];
        path.extend(rest.iter().map(|k| Seg::Key(k)));
        locate(self.path, self.source, &path)
    }
}

fn plain_name(s: &str) -> bool {
    !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

/// How many robots a formation has (Line: the family's `count`).
fn robot_count(f: &FormationFile, line_count: usize) -> usize {
    let shape = match f {
        FormationFile::Line { .. } => return line_count,
        FormationFile::Ring { count, .. } => return *count,
        FormationFile::Offsets(v) => return v.len(),
        FormationFile::Octahedron { .. } => Shape::Octahedron { radius: 1.0 },
        FormationFile::Cube { .. } => Shape::Cube { edge: 1.0 },
        FormationFile::Tetrahedron { .. } => Shape::Tetrahedron { radius: 1.0 },
        FormationFile::Icosahedron { .. } => Shape::Icosahedron { radius: 1.0 },
    };
    shape.offsets().len()
}

/// The world file a cell stands for (robots are placeholders: each trial
/// draws its own starts).
/// `robot_radius` is the Integrator entry's radius, resolved (from
/// `radius_of` when given).
fn cell_world(
    fam: &FamilyFile,
    robots: usize,
    dynm: &DynamicsEntryFile,
    label: &str,
    robot_radius: Option<f64>,
    strat: &StrategyFile,
) -> WorldFile {
    let (dynamics, dt, rate, duration, noise, aero) = match dynm {
        DynamicsEntryFile::Integrator {
            dt,
            control_rate,
            duration,
            noise_std,
            ..
        } => (
            DynamicsFile::Integrator,
            *dt,
            *control_rate,
            *duration,
            *noise_std,
            None,
        ),
        DynamicsEntryFile::Rigid {
            vehicle,
            dt,
            control_rate,
            duration,
            noise_std,
            aero,
            solver_iterations,
            ccd,
            prediction_distance,
            ..
        } => (
            DynamicsFile::Rigid {
                vehicle: vehicle.clone(),
                solver_iterations: *solver_iterations,
                ccd: *ccd,
                prediction_distance: *prediction_distance,
            },
            *dt,
            *control_rate,
            *duration,
            *noise_std,
            aero.clone(),
        ),
    };
    let (target, feedforward) = match &fam.target {
        BenchTargetFile::Static => (TargetFile::Static([0.0; 3]), false),
        BenchTargetFile::Moving { velocity, feedforward } => (
            TargetFile::Sinusoid {
                center: [0.0; 3],
                drift: *velocity,
                amplitude: [0.0; 3],
                omega: [0.0; 3],
                phase: [0.0; 3],
            },
            *feedforward,
        ),
    };
    WorldFile {
        name: format!("{}-{label}-{}", fam.name, strat.label),
        duration,
        dt,
        control_rate: Some(rate),
        dynamics,
        controller: ControllerFile {
            gain: fam.gain,
            target_feedforward: feedforward,
            law: strat.law.clone(),
            ..ControllerFile::default()
        },
        formation: fam.formation.clone(),
        target,
        target_radius: fam.target_radius,
        robots: RobotsFile::Positions(vec![[0.0; 3]; robots]),
        // One row per control update: what the bench's convergence time reads.
        record: RecordFile {
            every: 1.0 / rate,
            attitude: false,
            replay: false,
            aero: false,
        },
        comm_radius: None,
        // The seed is each trial's own (`trial::scenario`).
        sensing: SensingFile {
            noise_std: noise,
            ..SensingFile::default()
        },
        stop_on_collision: false,
        // By dynamics: rigid trials crash at their first contact.
        on_contact: None,
        expect: ExpectFile::default(),
        robot_radius,
        avoidance: strat.avoidance,
        count_predictions: true,
        golden: GoldenFile::default(),
        aero,
        comms: strat.comms.clone(),
    }
}

impl Suite {
    pub fn from_file(path: &Path) -> Result<Self, InputError> {
        let source = crate::error::read_input(path)?;
        Self::from_source(path, &source)
    }

    /// The validated scenario of a cell (starts are placeholders).
    pub fn cell(&self, family: usize, dynamics: usize, strategy: usize) -> &Scenario {
        &self.cells[(family * self.dynamics.len() + dynamics) * self.strategies.len() + strategy]
    }

    /// Trials in the whole suite (with `--trials` replacing the suite's),
    /// or `None` when the count overflows.
    pub fn total_trials(&self, trials_override: Option<usize>) -> Option<usize> {
        let per_family = self.dynamics.iter().try_fold(0usize, |acc, d| {
            let t = d.trials.unwrap_or(trials_override.unwrap_or(self.trials));
            acc.checked_add(t.checked_mul(self.strategies.len())?)
        })?;
        per_family.checked_mul(self.families.len())
    }

    /// Every distinct validation warning of the cells, in cell order.
    pub fn warnings(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for w in self.cells.iter().flat_map(|c| &c.warnings) {
            if !out.contains(w) {
                out.push(w.clone());
            }
        }
        out
    }

    /// Parses and validates a suite: the suite's own fields first (name,
    /// trials, lists; then each family, dynamics entry and strategy), then
    /// every cell through the world path.
    pub fn from_source(path: &Path, source: &str) -> Result<Self, InputError> {
        let f: SuiteFile = crate::error::parse_ron(path, source)?;
        let text = SuiteText { path, source };
        text.check_header(&f)?;
        // What only suites have: names, labels, counts, start areas.
        let counts = f
            .families
            .iter()
            .enumerate()
            .map(|(i, fam)| text.family_robots(&f.families[..i], i, fam))
            .collect::<Result<Vec<usize>, InputError>>()?;
        let mut dynamics: Vec<DynamicsEntry> = Vec::new();
        let mut radii: Vec<Option<f64>> = Vec::new();
        for (j, d) in f.dynamics.iter().enumerate() {
            let (entry, radius) = text.dynamics_entry(&dynamics, j, d)?;
            dynamics.push(entry);
            radii.push(radius);
        }
        let mut strategies: Vec<StrategyEntry> = Vec::new();
        for (k, s) in f.strategies.iter().enumerate() {
            if !plain_name(&s.label) || strategies.iter().any(|x| x.label == s.label) {
                return Err(text.err(
                    &[Seg::Key("strategies"), Seg::Index(k), Seg::Key("label")],
                    format!("strategy label {:?} is not a plain, unique name", s.label),
                    "use letters, digits, '-' or '_', once each",
                ));
            }
            strategies.push(StrategyEntry { label: s.label.clone() });
        }
        let cells_count = f
            .families
            .len()
            .checked_mul(f.dynamics.len())
            .and_then(|n| n.checked_mul(f.strategies.len()));
        if cells_count.is_none_or(|n| n > MAX_CELLS) {
            return Err(text.err(
                &[Seg::Key("strategies")],
                format!(
                    "the suite has {} families × {} dynamics × {} strategies, more than {MAX_CELLS} cells",
                    f.families.len(),
                    f.dynamics.len(),
                    f.strategies.len()
                ),
                "split it into several suite files",
            ));
        }
        let (cells, families) = text.cells(&f, &counts, &dynamics, &radii)?;
        Ok(Suite {
            name: f.name,
            seed: f.seed,
            trials: f.trials,
            families,
            dynamics,
            strategies,
            cells,
            source_hash: crate::fingerprint::fnv1a(source.as_bytes()),
        })
    }

    fn check_start(
        s: &StartFile,
        robots: usize,
        family: &str,
        err: &dyn Fn(String, &str) -> InputError,
    ) -> Result<(), InputError> {
        let area = |kind: &str, extent_ok: bool, d: f64| {
            if extent_ok && d.is_finite() && d >= 0.0 {
                Ok(())
            } else {
                Err(err(
                    format!("family {family}: {kind} needs half_extent > 0 and min_distance ≥ 0"),
                    "fix the start area",
                ))
            }
        };
        let positive = |x: &f64| x.is_finite() && *x > 0.0;
        match s {
            StartFile::Box {
                half_extent,
                min_distance,
            } => area("Box", half_extent.iter().all(positive), *min_distance),
            StartFile::Plane {
                half_extent,
                min_distance,
            } => area("Plane", half_extent.iter().all(positive), *min_distance),
            StartFile::Swap { pairs, jitter } => {
                if *pairs > robots / 2 || !(jitter.is_finite() && *jitter >= 0.0) {
                    return Err(err(
                        format!("family {family}: Swap needs 2·pairs ≤ robots and a finite jitter ≥ 0"),
                        "lower pairs",
                    ));
                }
                Ok(())
            }
        }
    }

    fn start(s: &StartFile) -> Start {
        match s {
            StartFile::Box {
                half_extent,
                min_distance,
            } => Start::Box {
                half_extent: Vector3::from(*half_extent),
                min_distance: *min_distance,
            },
            StartFile::Plane {
                half_extent,
                min_distance,
            } => Start::Plane {
                half_extent: *half_extent,
                min_distance: *min_distance,
            },
            StartFile::Swap { pairs, jitter } => Start::Swap {
                pairs: *pairs,
                jitter: *jitter,
            },
        }
    }
}

/// A suite file's text: locates its errors (steps of [`Suite::from_source`]).
struct SuiteText<'a> {
    path: &'a Path,
    source: &'a str,
}

impl SuiteText<'_> {
    fn at(&self, segs: &[Seg]) -> SourceLocation {
        locate(self.path, self.source, segs)
    }

    fn err(&self, segs: &[Seg], msg: String, hint: &str) -> InputError {
        InputError::new(msg).at(self.at(segs)).hint(hint)
    }

    /// The suite's name, trials, and non-empty lists.
    fn check_header(&self, f: &SuiteFile) -> Result<(), InputError> {
        if !plain_name(&f.name) {
            return Err(self.err(
                &[Seg::Key("name")],
                format!("suite `name` {:?} is not a plain name", f.name),
                "use letters, digits, '-' or '_'",
            ));
        }
        if f.trials == 0 || f.trials > MAX_TRIALS_PER_CELL {
            return Err(self.err(
                &[Seg::Key("trials")],
                format!("`trials` must be between 1 and {MAX_TRIALS_PER_CELL}, got {}", f.trials),
                "set trials per cell (as --trials); split a larger study with --shard K/M",
            ));
        }
        for (what, empty) in [
            ("families", f.families.is_empty()),
            ("dynamics", f.dynamics.is_empty()),
            ("strategies", f.strategies.is_empty()),
        ] {
            if empty {
                return Err(self.err(&[Seg::Key(what)], format!("`{what}` is empty"), "list at least one"));
            }
        }
        Ok(())
    }

    /// Family `i` (after `before`): a plain, unique name, 2 ≤ robots ≤ the
    /// world limit, a valid start area and a finite target velocity. Returns
    /// its robot count.
    fn family_robots(&self, before: &[FamilyFile], i: usize, fam: &FamilyFile) -> Result<usize, InputError> {
        let here = |k: &'static str| [Seg::Key("families"), Seg::Index(i), Seg::Key(k)];
        if !plain_name(&fam.name) || before.iter().any(|x| x.name == fam.name) {
            return Err(self.err(
                &here("name"),
                format!("family name {:?} is not a plain, unique name", fam.name),
                "use letters, digits, '-' or '_', once each",
            ));
        }
        let line_count = match (&fam.formation, fam.count) {
            (FormationFile::Line { .. }, None) => {
                return Err(self.err(
                    &here("formation"),
                    format!("family {}: `Line` needs `count`", fam.name),
                    "add count: N",
                ))
            }
            (_, c) => c.unwrap_or(0),
        };
        let count = robot_count(&fam.formation, line_count);
        if count > crate::scenario::MAX_ROBOTS {
            return Err(self.err(
                &here("formation"),
                format!(
                    "family {}: {count} robots is more than a world may have ({})",
                    fam.name,
                    crate::scenario::MAX_ROBOTS
                ),
                "use fewer robots",
            ));
        }
        if count < 2 {
            return Err(self.err(
                &here("formation"),
                format!("family {}: the formation needs ≥ 2 robots, it has {count}", fam.name),
                "a benchmark needs pairs of robots",
            ));
        }
        Suite::check_start(&fam.start, count, &fam.name, &|m, h| self.err(&here("start"), m, h))?;
        if let BenchTargetFile::Moving { velocity, .. } = &fam.target {
            if !velocity.iter().all(|x| x.is_finite()) {
                return Err(self.err(
                    &here("target"),
                    format!("family {}: velocity must be finite", fam.name),
                    "fix it",
                ));
            }
        }
        Ok(count)
    }

    /// Dynamics entry `j` (after `before`): a plain, unique label, its
    /// trials, and (integrator) its robot radius.
    fn dynamics_entry(
        &self,
        before: &[DynamicsEntry],
        j: usize,
        d: &DynamicsEntryFile,
    ) -> Result<(DynamicsEntry, Option<f64>), InputError> {
        let (label, trials) = match d {
            DynamicsEntryFile::Integrator { trials, label, .. } => {
                (label.clone().unwrap_or_else(|| "integrator".into()), *trials)
            }
            DynamicsEntryFile::Rigid { trials, label, .. } => {
                (label.clone().unwrap_or_else(|| "rigid".into()), *trials)
            }
        };
        let here = |k: &'static str| [Seg::Key("dynamics"), Seg::Index(j), Seg::Key(k)];
        if !plain_name(&label) {
            return Err(self.err(
                &here("label"),
                format!("dynamics label {label:?} is not a plain name"),
                "use letters, digits, '-' or '_'",
            ));
        }
        if before.iter().any(|x| x.label == label) {
            return Err(self.err(
                &[Seg::Key("dynamics"), Seg::Index(j)],
                format!("`dynamics` lists {label} twice"),
                "give each entry its own `label`",
            ));
        }
        let radius = match d {
            DynamicsEntryFile::Integrator {
                robot_radius,
                radius_of,
                ..
            } => self.integrator_radius(j, &label, *robot_radius, radius_of.as_deref())?,
            DynamicsEntryFile::Rigid { .. } => None,
        };
        if let Some(t) = trials.filter(|&t| t == 0 || t > MAX_TRIALS_PER_CELL) {
            return Err(self.err(
                &here("trials"),
                format!("`trials` must be between 1 and {MAX_TRIALS_PER_CELL}, got {t}"),
                "remove it (the suite's trials apply) or set a count in that range",
            ));
        }
        Ok((DynamicsEntry { label, trials }, radius))
    }

    /// An integrator entry's radius: exactly one of `robot_radius` and
    /// `radius_of` (a vehicle file's radius).
    fn integrator_radius(
        &self,
        j: usize,
        label: &str,
        robot_radius: Option<f64>,
        radius_of: Option<&str>,
    ) -> Result<Option<f64>, InputError> {
        match (robot_radius, radius_of) {
            (Some(r), None) => Ok(Some(r)),
            (None, Some(v)) => {
                let checker = crate::scenario::validate::Checker {
                    loc: &crate::scenario::validate::InFile {
                        path: self.path,
                        source: self.source,
                    },
                };
                let seg = [Seg::Key("dynamics"), Seg::Index(j), Seg::Key("radius_of")];
                let (_, vehicle) = checker.vehicle(&[], v).map_err(|e| match e.location {
                    Some(_) if e.missing_file.is_some() => InputError {
                        location: Some(self.at(&seg)),
                        ..e
                    },
                    _ => e,
                })?;
                Ok(Some(vehicle.radius))
            }
            _ => Err(self.err(
                &[Seg::Key("dynamics"), Seg::Index(j)],
                format!("dynamics entry {label}: give exactly one of `robot_radius` and `radius_of`"),
                "robot_radius: 0.1, or radius_of: \"../../vehicles/crazyflie.ron\" to pair with a rigid entry",
            )),
        }
    }

    /// Every (family, dynamics, strategy) cell through the world path, in
    /// order, and the families with their validated offsets.
    fn cells(
        &self,
        f: &SuiteFile,
        counts: &[usize],
        dynamics: &[DynamicsEntry],
        radii: &[Option<f64>],
    ) -> Result<(Vec<Scenario>, Vec<Family>), InputError> {
        let mut cells = Vec::new();
        let mut families = Vec::new();
        for (i, fam) in f.families.iter().enumerate() {
            for (j, d) in f.dynamics.iter().enumerate() {
                for (k, s) in f.strategies.iter().enumerate() {
                    let loc = CellLocator {
                        path: self.path,
                        source: self.source,
                        family: i,
                        dynamics: j,
                        strategy: k,
                    };
                    let world = cell_world(fam, counts[i], d, &dynamics[j].label, radii[j], s);
                    let cell = world::validate(&world, &loc)?;
                    cell.check_fits_in_memory()
                        .map_err(|e| e.at(loc.locate(&["duration"])))?;
                    cells.push(cell);
                }
            }
            let offsets = cells.last().map(|c: &Scenario| c.offsets.clone()).unwrap_or_default();
            let start = Suite::start(&fam.start);
            families.push(Family {
                name: fam.name.clone(),
                offsets,
                start,
            });
        }
        Ok((cells, families))
    }
}
