//! The one place the run-level tests write scenario text. Each test states
//! only what it varies; everything else is what most tests share, so a
//! change to the scenario format is made here once.

/// The echo state networks' drive (as in `scenarios/esn.toml`): the network
/// sees w·u − 0.5, both signs.
pub const ESN_DRIVE: &str = "inputs = [\"u\"]\namplitude = 1.0\noffset = -0.5";

/// A scenario's text. Defaults: `seed = 11`, `random-input`, the drive
/// `inputs = ["u"]`, `amplitude = 1.0`, τ = 1 s at one sample per step, the
/// paper's phases (none written), NARMA2..10 and Legendre (degrees 10 ×
/// delays 51). Values in `&str` are TOML, written as given.
#[derive(Clone, Debug)]
pub struct Scenario {
    name: Option<String>,
    seed: u64,
    /// `(plugin, parameters)`; `None` for a scenario on recorded data.
    model: Option<(String, Option<String>)>,
    input: String,
    drive: String,
    timing: (f64, u32),
    nodes: Option<Vec<String>>,
    lambda: Option<String>,
    readout: Vec<String>,
    phases: Option<(usize, usize, usize)>,
    tasks: Vec<Task>,
    trials: Option<u32>,
    grid: Option<String>,
    tail: String,
}

/// One `[[task]]`.
#[derive(Clone, Debug)]
pub struct Task {
    plugin: String,
    outputs: Option<Vec<String>>,
    capacity: Option<(u32, u32)>,
}

impl Task {
    pub fn narma() -> Self {
        Task {
            plugin: "narma".into(),
            outputs: None,
            capacity: None,
        }
    }

    pub fn legendre(degrees: u32, delays: u32) -> Self {
        Task {
            plugin: "legendre".into(),
            outputs: None,
            capacity: Some((degrees, delays)),
        }
    }

    /// Keep only these targets.
    pub fn outputs(mut self, outputs: &[&str]) -> Self {
        self.outputs = Some(outputs.iter().map(|o| o.to_string()).collect());
        self
    }
}

impl Scenario {
    /// A scenario around the component `plugin` (an id or a file path).
    pub fn around(plugin: &str) -> Self {
        Scenario {
            name: None,
            seed: 11,
            model: Some((plugin.into(), None)),
            input: "plugin = \"random-input\"".into(),
            drive: "inputs = [\"u\"]\namplitude = 1.0".into(),
            timing: (1.0, 1),
            nodes: None,
            lambda: None,
            readout: Vec::new(),
            phases: None,
            tasks: vec![Task::narma(), Task::legendre(10, 51)],
            trials: None,
            grid: None,
            tail: String::new(),
        }
    }

    /// The small echo state network of the run-mechanics tests (fast
    /// trials): `n` nodes, all read, at the paper's input offset.
    pub fn small_esn(n: usize) -> Self {
        Self::around("esn")
            .parameters(&format!("n = {n}, seed = 4"))
            .drive(ESN_DRIVE)
            .nodes(&[&format!("x[0..{n}]")])
    }

    /// A scenario on recorded data: no model, input, drive or timing (the
    /// `[data]` section goes in with [`Scenario::section`]).
    pub fn on_data() -> Self {
        Scenario {
            model: None,
            ..Self::around("")
        }
    }

    pub fn name(mut self, name: &str) -> Self {
        self.name = Some(name.into());
        self
    }

    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// The inside of the model's `parameters = { ... }` (may be empty).
    pub fn parameters(mut self, parameters: &str) -> Self {
        if let Some((_, p)) = &mut self.model {
            *p = Some(parameters.into());
        }
        self
    }

    /// The body of `[input]`.
    pub fn input(mut self, body: &str) -> Self {
        self.input = body.into();
        self
    }

    /// The body of `[drive]`.
    pub fn drive(mut self, body: &str) -> Self {
        self.drive = body.into();
        self
    }

    pub fn timing(mut self, tau: f64, samples_per_step: u32) -> Self {
        self.timing = (tau, samples_per_step);
        self
    }

    /// The readout's node names (each a string in `nodes = [...]`).
    pub fn nodes(mut self, nodes: &[&str]) -> Self {
        self.nodes = Some(nodes.iter().map(|n| n.to_string()).collect());
        self
    }

    pub fn lambda(mut self, lambda: &str) -> Self {
        self.lambda = Some(lambda.into());
        self
    }

    /// More `[readout]` lines (noise, solver).
    pub fn readout(mut self, lines: &str) -> Self {
        self.readout.push(lines.into());
        self
    }

    pub fn phases(mut self, washout: usize, train: usize, eval: usize) -> Self {
        self.phases = Some((washout, train, eval));
        self
    }

    /// Replace the default tasks.
    pub fn tasks(mut self, tasks: impl IntoIterator<Item = Task>) -> Self {
        self.tasks = tasks.into_iter().collect();
        self
    }

    /// `[sweep]`: trials per point and the inside of `grid = { ... }`
    /// (empty: no grid).
    pub fn sweep(mut self, trials: u32, grid: &str) -> Self {
        self.trials = Some(trials);
        self.grid = (!grid.is_empty()).then(|| grid.into());
        self
    }

    /// A further section, e.g. `[capacity]`, `[report]`, `[dump]`, `[data]`.
    pub fn section(mut self, name: &str, body: &str) -> Self {
        self.tail += &format!("[{name}]\n{body}\n");
        self
    }

    pub fn toml(&self) -> String {
        let mut t = String::new();
        let mut line = |s: &str| {
            t += s;
            t.push('\n');
        };
        if let Some(name) = &self.name {
            line(&format!("name = \"{name}\""));
        }
        line(&format!("seed = {}", self.seed));
        if let Some((plugin, parameters)) = &self.model {
            line("[model]");
            line(&format!("plugin = \"{plugin}\""));
            if let Some(p) = parameters {
                line(&format!("parameters = {{ {p} }}"));
            }
            line("[input]");
            line(&self.input);
            line("[drive]");
            line(&self.drive);
            line("[timing]");
            line(&format!("tau = {:?}", self.timing.0));
            line(&format!("samples_per_step = {}", self.timing.1));
        }
        line("[readout]");
        if let Some(nodes) = &self.nodes {
            line(&format!("nodes = [{}]", quoted(nodes)));
        }
        if let Some(lambda) = &self.lambda {
            line(&format!("lambda = {lambda}"));
        }
        for l in &self.readout {
            line(l);
        }
        if let Some((washout, train, eval)) = self.phases {
            line(&format!(
                "[phases]\nwashout = {washout}\ntrain = {train}\neval = {eval}"
            ));
        }
        for task in &self.tasks {
            line("[[task]]");
            line(&format!("plugin = \"{}\"", task.plugin));
            if let Some(outputs) = &task.outputs {
                line(&format!("outputs = [{}]", quoted(outputs)));
            }
            if let Some((degrees, delays)) = task.capacity {
                line(&format!(
                    "capacity = {{ degrees = {degrees}, delays = {delays} }}"
                ));
            }
        }
        if self.trials.is_some() || self.grid.is_some() {
            line("[sweep]");
        }
        if let Some(trials) = self.trials {
            line(&format!("trials = {trials}"));
        }
        if let Some(grid) = &self.grid {
            line(&format!("grid = {{ {grid} }}"));
        }
        t + &self.tail
    }
}

fn quoted(names: &[String]) -> String {
    let quoted: Vec<String> = names.iter().map(|n| format!("\"{n}\"")).collect();
    quoted.join(", ")
}
