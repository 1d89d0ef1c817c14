//! Range checks serde cannot express, each a located one-line error; for a
//! grid point the error points at the sweep entry that set the value.

use super::{Lambda, Scenario, ScenarioError, ScenarioSpec, MAX_STEPS};

impl Scenario {
    /// The name becomes the default folder `runs/<name>`: it must stay there.
    pub(super) fn validate_name(&self) -> Result<(), ScenarioError> {
        let Some(name) = &self.base.name else {
            return Ok(());
        };
        let bad = name.is_empty()
            || name == "."
            || name.contains("..")
            || name.contains(['/', '\\', '\0'])
            || name.trim() != name;
        if bad {
            return Err(self.error(
                "name",
                format!(
                    "'{name}' cannot name a folder under runs/: use letters, digits, '-', '_' or \
                     '.' without path separators or '..' (or set `output` for another folder)"
                ),
            ));
        }
        Ok(())
    }

    /// Range checks that serde cannot express. `overrides` are the grid
    /// values in force; errors in them point at the sweep entry.
    pub(super) fn validate(
        &self,
        spec: &ScenarioSpec,
        overrides: &[(String, toml::Value)],
    ) -> Result<(), ScenarioError> {
        let at = |key: &str| self.override_key(key, overrides);
        let err = |key: &str, reason: String| Err(self.error(&at(key), reason));
        if let Some(profile) = &spec.report.findings {
            if !super::FINDINGS_PROFILES.contains(&profile.as_str()) {
                return err(
                    "report.findings",
                    format!(
                        "no findings profile '{profile}'; known: {}",
                        super::FINDINGS_PROFILES.join(", ")
                    ),
                );
            }
        }
        if !(spec.timing.tau.is_finite() && spec.timing.tau > 0.0) {
            return err(
                "timing.tau",
                format!("the hold time must be > 0 s, got {}", spec.timing.tau),
            );
        }
        if let Some(data) = &spec.data {
            return self.validate_data(spec, data, overrides);
        }
        self.validate_body(spec, overrides)
    }

    /// The checks of a scenario with a simulated body.
    fn validate_body(
        &self,
        spec: &ScenarioSpec,
        overrides: &[(String, toml::Value)],
    ) -> Result<(), ScenarioError> {
        let at = |key: &str| self.override_key(key, overrides);
        let err = |key: &str, reason: String| Err(self.error(&at(key), reason));
        if spec.timing.samples_per_step == 0 {
            return err("timing.samples_per_step", "must be at least 1".into());
        }
        let input = &spec.input;
        match (&input.file, input.plugin.is_empty()) {
            (None, true) => {
                return err(
                    "input",
                    "name an input generator `plugin`, or a `file` and `column` to replay".into(),
                )
            }
            (Some(_), false) => {
                return err(
                    "input.file",
                    "give either a generator `plugin` or a `file` to replay, not both".into(),
                )
            }
            (Some(_), true) if input.column.is_none() => {
                return err("input.column", "name the column of `file` to replay".into())
            }
            (Some(_), true) if !input.parameters.is_empty() => {
                return err(
                    "input.parameters",
                    "a replayed file takes no parameters".into(),
                )
            }
            (None, false) if input.column.is_some() => {
                return err("input.column", "`column` goes with `file`".into())
            }
            _ => {}
        }
        if !(spec.drive.amplitude.is_finite() && spec.drive.amplitude >= 0.0) {
            return err(
                "drive.amplitude",
                format!("must be >= 0, got {}", spec.drive.amplitude),
            );
        }
        if !spec.drive.offset.is_finite() {
            return err("drive.offset", "must be finite".into());
        }
        if !(spec.drive.unit.is_finite() && spec.drive.unit != 0.0) {
            return err(
                "drive.unit",
                format!("must be finite and nonzero, got {}", spec.drive.unit),
            );
        }
        let peak = spec.drive.offset + spec.drive.amplitude * spec.drive.unit;
        if !peak.is_finite() {
            return err(
                "drive.amplitude",
                format!(
                    "offset + amplitude × unit = {} + {} × {} overflows",
                    spec.drive.offset, spec.drive.amplitude, spec.drive.unit
                ),
            );
        }
        if spec.drive.inputs.is_empty() {
            return err(
                "drive.inputs",
                "name at least one model input to drive".into(),
            );
        }
        if spec.readout.nodes.is_empty() {
            return err(
                "readout.nodes",
                "name at least one model output to read".into(),
            );
        }
        self.validate_analysis(spec, overrides)
    }

    /// The checks shared by simulated bodies and recordings: readout,
    /// phases, tasks, capacity and output options.
    fn validate_analysis(
        &self,
        spec: &ScenarioSpec,
        overrides: &[(String, toml::Value)],
    ) -> Result<(), ScenarioError> {
        let at = |key: &str| self.override_key(key, overrides);
        let err = |key: &str, reason: String| Err(self.error(&at(key), reason));
        let p = &spec.phases;
        if let Lambda::Fixed(x) = spec.readout.lambda {
            if !(x.is_finite() && x >= 0.0) {
                return err(
                    "readout.lambda",
                    format!("must be a number >= 0 or \"auto\", got {x}"),
                );
            }
        }
        if let Some(floor) = spec.readout.noise_floor {
            if !(floor.is_finite() && floor >= 0.0) {
                return err(
                    "readout.noise_floor",
                    format!("must be a finite number >= 0, got {floor}"),
                );
            }
        }
        if let Some(noise) = &spec.readout.noise {
            let bad = |v: f64| !(v.is_finite() && v >= 0.0);
            match (&noise.std, noise.relative) {
                (Some(_), Some(_)) | (None, None) => {
                    return err(
                        "readout.noise",
                        "give exactly one of `std` (node units) and `relative` \
                         (fraction of each node's standard deviation)"
                            .into(),
                    )
                }
                (None, Some(r)) if bad(r) => {
                    return err(
                        "readout.noise.relative",
                        format!("must be a finite number >= 0, got {r}"),
                    )
                }
                (Some(crate::scenario::spec::NoiseStd::One(v)), None) if bad(*v) => {
                    return err(
                        "readout.noise.std",
                        format!("must be a finite number >= 0, got {v}"),
                    )
                }
                (Some(crate::scenario::spec::NoiseStd::PerNode(v)), None) => {
                    if let Some((i, x)) = v.iter().enumerate().find(|(_, &x)| bad(x)) {
                        return err(
                            "readout.noise.std",
                            format!("element {i} must be a finite number >= 0, got {x}"),
                        );
                    }
                }
                _ => {}
            }
        }
        if p.train == 0 || p.eval == 0 {
            return err(
                if p.train == 0 {
                    "phases.train"
                } else {
                    "phases.eval"
                },
                format!(
                    "train and eval must be at least 1 step (train = {}, eval = {})",
                    p.train, p.eval
                ),
            );
        }
        let auto = spec.readout.lambda == Lambda::Auto;
        if auto && (spec.readout.folds < 2 || spec.readout.folds > p.train) {
            return err(
                "readout.folds",
                format!(
                    "must be between 2 and the training length {}, got {}",
                    p.train, spec.readout.folds
                ),
            );
        }
        if p.total() > MAX_STEPS {
            return err(
                "phases",
                format!(
                    "washout + train + eval = {} exceeds {MAX_STEPS} steps",
                    p.total()
                ),
            );
        }
        if spec.tasks.is_empty() {
            return err("task", "define at least one [[task]]".into());
        }
        for (i, task) in spec.tasks.iter().enumerate() {
            if let Some(grid) = task.capacity {
                if grid.degrees == 0 || grid.delays == 0 {
                    return err(
                        &format!("task.{i}.capacity"),
                        "degrees and delays must be at least 1".into(),
                    );
                }
            }
        }
        if let Some(ipc) = &spec.ipc {
            if let Err((key, reason)) = ipc.validate(p.washout) {
                return err(&format!("capacity.{key}"), reason);
            }
        }
        if let Some(limit) = spec.run.trial_timeout {
            if !(limit.is_finite() && limit > 0.0) {
                return err(
                    "run.trial_timeout",
                    format!("must be a number of seconds > 0, got {limit}"),
                );
            }
        }
        if let Some(format) = &spec.dump.format {
            if format != "csv" && format != "npz" {
                return err(
                    "dump.format",
                    format!("must be \"csv\" or \"npz\", got \"{format}\""),
                );
            }
        }
        if let Some(which) = &spec.dump.which {
            if which != "first" && which != "all" {
                return err(
                    "dump.which",
                    format!("must be \"first\" or \"all\", got \"{which}\""),
                );
            }
        }
        Ok(())
    }

    /// The checks of a `[data]` scenario: the sections a recording replaces
    /// are absent, and the recording's own keys make sense.
    fn validate_data(
        &self,
        spec: &ScenarioSpec,
        data: &super::DataSpec,
        overrides: &[(String, toml::Value)],
    ) -> Result<(), ScenarioError> {
        let at = |key: &str| self.override_key(key, overrides);
        let err = |key: &str, reason: String| Err(self.error(&at(key), reason));
        for section in ["model", "input", "drive"] {
            if self.raw.contains_key(section) {
                return err(
                    section,
                    format!(
                        "[data] takes the place of [model], [input] and [drive]: a recording \
                         has no [{section}]; remove one of them"
                    ),
                );
            }
        }
        if !spec.readout.nodes.is_empty() {
            return err(
                "readout.nodes",
                "with [data] the nodes are `data.nodes` (columns of the recording)".into(),
            );
        }
        if spec.readout.noise.is_some() {
            return err(
                "readout.noise",
                "sensor noise is simulated for a simulated body; a recording carries its own"
                    .into(),
            );
        }
        if data.file.patterns().is_empty() || data.file.patterns().iter().any(|f| f.is_empty()) {
            return err("data.file", "name at least one recording file".into());
        }
        if data.input.is_empty() {
            return err("data.input", "name the input column".into());
        }
        if data.nodes.is_empty() {
            return err("data.nodes", "name at least one node column".into());
        }
        if data.samples_per_step == 0 {
            return err("data.samples_per_step", "must be at least 1".into());
        }
        if !(spec.timing.tau.is_finite() && spec.timing.tau > 0.0) {
            return err(
                "timing.tau",
                format!("the hold time must be > 0 s, got {}", spec.timing.tau),
            );
        }
        if self.base.sweep.trials != 1 {
            return err(
                "sweep.trials",
                "a recording is one trial per file: list several files in `data.file` instead"
                    .into(),
            );
        }
        self.validate_analysis(spec, overrides)
    }

    /// Sections a scenario without `[data]` cannot do without (serde lets
    /// them default so that a `[data]` scenario may leave them out).
    pub(super) fn validate_sections(&self) -> Result<(), ScenarioError> {
        if self.base.data.is_some() {
            return Ok(());
        }
        for section in ["model", "input", "drive", "timing", "readout"] {
            if !self.raw.contains_key(section) {
                return Err(self.error(
                    "",
                    format!("missing key `{section}` (or a [data] section in place of a body)"),
                ));
            }
        }
        Ok(())
    }
}
