//! Every kind of bad scenario gets one clear line naming file, position,
//! key and reason; random mutations of valid scenarios never panic.

use super::mutate::{cases, first_seed, Mutator};
use super::*;

/// A small valid scenario touching every section.
const BASE: &str = r#"seed = 3
[model]
plugin = "delay-line"
parameters = { taps = 8 }
[input]
plugin = "random-input"
[drive]
inputs = ["u"]
amplitude = 1.0
[timing]
tau = 1.0
samples_per_step = 1
[readout]
nodes = ["y"]
lambda = 1e-6
[phases]
washout = 10
train = 100
eval = 100
[[task]]
plugin = "narma"
[[task]]
plugin = "legendre"
capacity = { degrees = 2, delays = 3 }
[sweep]
trials = 4
grid = { "timing.tau" = [0.5, 1.0], "model.parameters.taps" = [4, 8] }
[dump]
csv = true
[run]
isolate = false
"#;

fn parse(text: &str) -> Result<Scenario, ScenarioError> {
    let scenario = Scenario::parse(Path::new("s.toml"), text)?;
    scenario.points()?;
    Ok(scenario)
}

/// Replace the first `old` in BASE by `new` and return the error.
fn broken(old: &str, new: &str) -> ScenarioError {
    assert!(BASE.contains(old), "{old}");
    match parse(&BASE.replacen(old, new, 1)) {
        Ok(_) => panic!("replacing {old:?} by {new:?} was accepted"),
        Err(e) => e,
    }
}

#[track_caller]
fn expect(e: &ScenarioError, line: usize, key: &str, reason: &str) {
    let text = e.to_string();
    assert!(!text.contains('\n'), "not one line: {text}");
    assert!(text.starts_with("s.toml:"), "{text}");
    assert_eq!(e.position.map(|p| p.0), Some(line), "{text}");
    assert_eq!(e.key, key, "{text}");
    assert!(text.contains(reason), "{text} lacks {reason:?}");
}

#[test]
fn the_base_scenario_is_valid() {
    let s = parse(BASE).unwrap();
    assert_eq!(s.points().unwrap().len(), 4);
}

#[test]
fn syntax_errors_name_the_line() {
    let e = broken("tau = 1.0", "tau = 1.0.0");
    expect(&e, 11, "", "invalid TOML");
    assert!(e.to_string().contains("`tau = 1.0.0`"), "{e}");
    // toml's hint on a second line is folded into the one line.
    expect(
        &broken("[timing]", "[timing"),
        10,
        "",
        "invalid table header; expected",
    );
    expect(
        &broken("tau = 1.0", "tau = 1.0\ntau = 2"),
        12,
        "",
        "duplicate key",
    );
}

#[test]
fn unknown_keys_are_named() {
    expect(
        &broken("samples_per_step = 1", "samples_per_step = 1\ntua = 2"),
        13,
        "timing.tua",
        "unknown key `tua`, expected `tau` or `samples_per_step`",
    );
    expect(
        &broken("seed = 3", "seed = 3\nsed = 4"),
        2,
        "sed",
        "unknown key `sed`",
    );
    expect(
        &broken("plugin = \"narma\"", "plugin = \"narma\"\nnmaes = []"),
        22,
        "task.0.nmaes",
        "unknown key",
    );
}

#[test]
fn wrong_types_are_named() {
    expect(
        &broken("tau = 1.0", "tau = \"fast\""),
        11,
        "timing.tau",
        "invalid type: string \"fast\", expected a number",
    );
    expect(
        &broken("trials = 4", "trials = 4.5"),
        26,
        "sweep.trials",
        "expected a whole number >= 0",
    );
    expect(
        &broken("trials = 4", "trials = -1"),
        26,
        "sweep.trials",
        "integer `-1`",
    );
    expect(&broken("seed = 3\n", ""), 1, "", "missing key `seed`");
    expect(
        &broken("tau = 1.0\n", ""),
        10,
        "timing",
        "missing key `tau`",
    );
}

#[test]
fn out_of_range_values_are_named() {
    expect(
        &broken("tau = 1.0", "tau = 0"),
        11,
        "timing.tau",
        "must be > 0 s",
    );
    expect(
        &broken("tau = 1.0", "tau = nan"),
        11,
        "timing.tau",
        "must be > 0 s",
    );
    expect(
        &broken("amplitude = 1.0", "amplitude = -2"),
        9,
        "drive.amplitude",
        ">= 0",
    );
    expect(
        &broken("amplitude = 1.0", "amplitude = 1e308\nunit = 1e308"),
        9,
        "drive.amplitude",
        "overflows",
    );
    expect(
        &broken("eval = 100", "eval = 2000000"),
        16,
        "phases",
        "exceeds 1000000 steps",
    );
    expect(
        &broken("washout = 10", "washout = 9223372036854775807"),
        16,
        "phases",
        "exceeds",
    );
    expect(
        &broken("train = 100", "train = 0"),
        18,
        "phases.train",
        "at least 1 step",
    );
    expect(
        &broken("eval = 100", "eval = 0"),
        19,
        "phases.eval",
        "at least 1 step",
    );
    expect(
        &broken("samples_per_step = 1", "samples_per_step = 0"),
        12,
        "timing.samples_per_step",
        "at least 1",
    );
    expect(
        &broken("lambda = 1e-6", "lambda = -1"),
        15,
        "readout.lambda",
        ">= 0 or \"auto\"",
    );
    expect(
        &broken("lambda = 1e-6", "lambda = \"manual\""),
        15,
        "readout.lambda",
        "\"auto\"",
    );
    expect(
        &broken("trials = 4", "trials = 100001"),
        26,
        "sweep.trials",
        "at most 100000",
    );
    expect(
        &broken("trials = 4", "trials = 0"),
        26,
        "sweep.trials",
        "at least 1",
    );
    expect(
        &broken("degrees = 2", "degrees = 0"),
        24,
        "task.1.capacity",
        "at least 1",
    );
    expect(
        &broken("csv = true", "csv = true\nwhich = \"some\""),
        30,
        "dump.which",
        "\"first\" or \"all\"",
    );
}

#[test]
fn folds_matter_only_with_automatic_lambda() {
    parse(&BASE.replace("[readout]\n", "[readout]\nfolds = 1\n")).unwrap();
    let auto = BASE.replace("lambda = 1e-6", "lambda = \"auto\"\nfolds = 1");
    let e = parse(&auto).unwrap_err();
    expect(&e, 16, "readout.folds", "between 2 and");
}

#[test]
fn grid_errors_point_at_the_grid_value() {
    let grid = "grid = { \"timing.tau\" = [0.5, 1.0], \"model.parameters.taps\" = [4, 8] }";
    let e = broken(grid, "grid = { \"timing.tau\" = [0.5, -1.0] }");
    expect(&e, 27, "sweep.grid.timing.tau.1", "must be > 0 s");
    assert_eq!(e.position, Some((27, 31)), "{e}");
    assert!(e.reason.contains("(at grid point timing.tau=-1.0)"), "{e}");
    let e = broken(grid, "grid = { \"timing.tau\" = [0.5, \"x\"] }");
    expect(
        &e,
        27,
        "sweep.grid.timing.tau.1",
        "\"x\" does not fit 'timing.tau'",
    );
    let e = broken(grid, "grid = { \"timing.tua\" = [1] }");
    expect(
        &e,
        27,
        "sweep.grid.timing.tua",
        "not a key of this scenario",
    );
    let e = broken(grid, "grid = { \"output\" = [\"x\"] }");
    expect(&e, 27, "sweep.grid.output", "cannot be swept");
    let e = broken(grid, "grid = { \"seed\" = [1, -1] }");
    expect(&e, 27, "sweep.grid.seed.1", "-1 does not fit 'seed'");
    let e = broken(grid, "grid = { \"timing.tau\" = [] }");
    expect(&e, 27, "sweep.grid.timing.tau", "lists no values");
}

#[test]
fn grids_too_large_are_refused_before_expanding() {
    let values: Vec<String> = (1..=400).map(|i| i.to_string()).collect();
    let list = values.join(", ");
    let grid = format!(
        "grid = {{ \"timing.samples_per_step\" = [{list}], \"phases.washout\" = [{list}] }}"
    );
    let text = BASE.replacen(
        "grid = { \"timing.tau\" = [0.5, 1.0], \"model.parameters.taps\" = [4, 8] }",
        &grid,
        1,
    );
    let e = parse(&text).unwrap_err();
    expect(
        &e,
        27,
        "sweep.grid",
        "the grid has 400 × 400 points; at most",
    );
    let text = BASE.replacen("trials = 4", "trials = 100000", 1).replacen(
        "grid = { \"timing.tau\" = [0.5, 1.0], \"model.parameters.taps\" = [4, 8] }",
        &format!("grid = {{ \"timing.samples_per_step\" = [{list}] }}"),
        1,
    );
    let e = parse(&text).unwrap_err();
    expect(&e, 26, "sweep.trials", "400 points × 100000 trials");
}

#[test]
fn an_unreadable_file_says_so() {
    let e = Scenario::load(Path::new("/nonexistent/s.toml")).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("/nonexistent/s.toml: cannot read the file"),
        "{e}"
    );
}

#[test]
fn a_scenario_in_the_working_directory_resolves_plugins_from_it() {
    let s = Scenario::parse(Path::new("s.toml"), BASE).unwrap();
    assert_eq!(s.dir(), PathBuf::from("."));
}

/// Mutations of valid scenarios: parsing and grid expansion give a
/// scenario or one clear line, never a panic. `PHYSRC_FUZZ_CASES` sets the
/// number of cases (e.g. 100000 by hand), `PHYSRC_FUZZ_SEED` the first seed.
#[test]
fn fuzz_scenario_parser_never_panics() {
    let bases = [
        BASE,
        include_str!("../../../scenarios/quick.toml"),
        include_str!("../../../scenarios/esn.toml"),
        include_str!("../../../scenarios/paper.toml"),
    ];
    let first = first_seed();
    let n = cases(1500);
    let mut valid = 0;
    for case in 0..n as u64 {
        let seed = first.wrapping_add(case);
        let base = bases[(seed % bases.len() as u64) as usize];
        let text = Mutator::new(seed).mutate(base);
        match std::panic::catch_unwind(|| check_one(&text)) {
            Ok(true) => valid += 1,
            Ok(false) => {}
            Err(_) => panic!("case seed {seed} panicked (PHYSRC_FUZZ_SEED={seed} PHYSRC_FUZZ_CASES=1 reproduces it); text:\n{text}"),
        }
    }
    // Both outcomes must be common, or the mutations test little.
    if n >= 100 {
        assert!(
            valid > n / 20 && valid < n - n / 20,
            "{valid} of {n} mutations were valid"
        );
    }
}

/// Parse and expand; true if the text was a valid scenario.
fn check_one(text: &str) -> bool {
    let lines = text.lines().count() + 1;
    let check_error = |e: &ScenarioError| {
        let message = e.to_string();
        assert!(!message.contains('\n'), "not one line: {message:?}");
        assert!(!e.reason.is_empty());
        if let Some((line, col)) = e.position {
            assert!(line >= 1 && line <= lines && col >= 1, "{message}");
        }
    };
    match Scenario::parse(Path::new("fuzz.toml"), text) {
        Err(e) => check_error(&e),
        Ok(s) => {
            // Expanding a big grid is slow, not wrong: keep the fuzz fast.
            if s.point_count().is_ok_and(|n| n <= 64) {
                match s.points() {
                    Err(e) => check_error(&e),
                    Ok(points) => {
                        for p in &points {
                            let _ = s.trial_seed(p, 0);
                            let _ = p.label();
                        }
                        return true;
                    }
                }
            }
        }
    }
    false
}

/// Cases the fuzz found, kept as regressions.
#[test]
fn fuzz_regressions() {
    // Phases whose sum overflows usize panicked in debug builds; they are refused.
    let phases_refused = !check_one(
        &BASE
            .replace(
                "washout = 10",
                "washout = 9223372036854775807\ntrain = 9223372036854775807",
            )
            .replacen("train = 100\n", "", 1),
    );
    assert!(
        phases_refused,
        "phases summing past usize::MAX were accepted"
    );
    // A grid whose point count overflows usize panicked (capacity overflow).
    let many: Vec<String> = (0..1000).map(|i| format!("{i}")).collect();
    let axes: Vec<String> = (0..8)
        .map(|a| format!("\"model.parameters.p{a}\" = [{}]", many.join(",")))
        .collect();
    let grid_refused = !check_one(&BASE.replacen(
        "grid = { \"timing.tau\" = [0.5, 1.0], \"model.parameters.taps\" = [4, 8] }",
        &format!("grid = {{ {} }}", axes.join(", ")),
        1,
    ));
    assert!(grid_refused, "a grid of 1000^8 points was expanded");
}

/// The trial count a scenario's header comment promises (the first
/// "(840 trials"), if it names one.
fn promised_trials(text: &str) -> Option<usize> {
    let header: String = text
        .lines()
        .take_while(|l| l.starts_with('#'))
        .map(|l| l.trim_start_matches('#').trim())
        .collect::<Vec<_>>()
        .join(" ");
    header.match_indices('(').find_map(|(start, _)| {
        let rest = &header[start + 1..];
        let digits: String = rest.chars().take_while(|c| c.is_ascii_digit()).collect();
        let follows = rest[digits.len()..].trim_start().starts_with("trials");
        (follows && !digits.is_empty())
            .then(|| digits.parse().ok())
            .flatten()
    })
}

#[test]
fn every_shipped_scenario_expands_to_the_trials_its_header_promises() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    let mut checked = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let s = Scenario::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let trials =
            s.points().unwrap_or_else(|e| panic!("{e}")).len() * s.base.sweep.trials as usize;
        let text = std::fs::read_to_string(&path).unwrap();
        if let Some(promised) = promised_trials(&text) {
            assert_eq!(
                trials,
                promised,
                "{}: header says {promised} trials",
                path.display()
            );
            checked += 1;
        }
    }
    // The paper, calibration and follow-up scenarios all state their size.
    assert!(checked >= 8, "only {checked} headers name a trial count");
}

#[test]
fn promised_trials_reads_the_first_parenthesised_trial_count() {
    assert_eq!(
        promised_trials("# a (840 trials, about\n# b\nname = 1"),
        Some(840)
    );
    assert_eq!(promised_trials("# a (60\n# trials) b"), Some(60));
    assert_eq!(promised_trials("# (README) 2 trials (3 trials)"), Some(3));
    assert_eq!(promised_trials("# 2 trials each\nname = 1"), None);
}

#[test]
fn readout_noise_and_floor_errors_name_their_key() {
    let with = |line: &str| broken("lambda = 1e-6", &format!("lambda = 1e-6\n{line}"));
    expect(
        &with("noise_floor = -1e-8"),
        16,
        "readout.noise_floor",
        "finite number >= 0",
    );
    expect(
        &with("noise = { seed = 2 }"),
        16,
        "readout.noise",
        "exactly one of `std`",
    );
    expect(
        &with("noise = { std = 0.1, relative = 0.01 }"),
        16,
        "readout.noise",
        "exactly one of `std`",
    );
    expect(
        &with("noise = { relative = -0.5 }"),
        16,
        "readout.noise.relative",
        "finite number >= 0",
    );
    expect(
        &with("noise = { std = [0.1, nan] }"),
        16,
        "readout.noise.std",
        "element 1",
    );
    expect(&with("cv = \"best\""), 16, "readout.cv", "one-se");
    let ok = BASE.replacen(
        "lambda = 1e-6",
        "lambda = \"auto\"\ncv = \"one-se\"\nsolver = \"svd\"\nnoise = { relative = 1e-4, seed = 3 }",
        1,
    );
    assert!(parse(&ok).is_ok());
}

#[test]
fn a_seed_axis_draws_the_trial_seeds_of_separate_scenarios() {
    let grid = "grid = { \"timing.tau\" = [0.5, 1.0], \"model.parameters.taps\" = [4, 8] }";
    let swept = parse(&BASE.replacen(
        grid,
        "grid = { \"timing.tau\" = [0.5, 1.0], \"seed\" = [3, 7] }",
        1,
    ))
    .unwrap();
    let points = swept.points().unwrap();
    assert_eq!(points.len(), 4);
    for seed in [3u64, 7] {
        let alone = parse(
            &BASE
                .replacen("seed = 3", &format!("seed = {seed}"), 1)
                .replacen(grid, "grid = { \"timing.tau\" = [0.5, 1.0] }", 1),
        )
        .unwrap();
        let alone_points = alone.points().unwrap();
        let slice: Vec<&Point> = points.iter().filter(|p| p.spec.seed == seed).collect();
        assert_eq!(slice.len(), 2);
        for (p, q) in slice.iter().zip(&alone_points) {
            assert!(p.label().contains(&format!("seed={seed}")), "{}", p.label());
            assert_eq!(p.seed_label(), q.label());
            for trial in 0..4 {
                assert_eq!(swept.trial_seed(p, trial), alone.trial_seed(q, trial));
            }
        }
    }
    // The two seed sets differ at the same τ (axes in key order: seed, τ).
    assert_eq!(points[0].seed_label(), points[2].seed_label());
    assert_ne!(
        swept.trial_seed(&points[0], 0),
        swept.trial_seed(&points[2], 0)
    );
}

#[test]
fn readout_and_task_axes_keep_the_trial_seeds_and_share_the_simulation() {
    let grid = "grid = { \"timing.tau\" = [0.5, 1.0], \"model.parameters.taps\" = [4, 8] }";
    let swept = parse(&BASE.replacen(
        grid,
        "grid = { \"timing.tau\" = [0.5, 1.0], \"readout.lambda\" = [1e-6, 1e-3], \
         \"task.0.parameters.order\" = [2, 3], \"readout.nodes\" = [[\"y\"], [\"taps[0..2]\"]] }",
        1,
    ))
    .unwrap();
    let alone = parse(&BASE.replacen(grid, "grid = { \"timing.tau\" = [0.5, 1.0] }", 1)).unwrap();
    let points = swept.points().unwrap();
    let alone_points = alone.points().unwrap();
    assert_eq!(points.len(), 16);
    for p in &points {
        // Only τ decides the seeds: each point draws those of the plain
        // scenario's point at its τ.
        let q = alone_points
            .iter()
            .find(|q| q.spec.timing.tau == p.spec.timing.tau)
            .unwrap();
        assert_eq!(p.seed_label(), q.label());
        for trial in 0..4 {
            assert_eq!(swept.trial_seed(p, trial), alone.trial_seed(q, trial));
        }
    }
    // The simulation is shared along λ and the task's order, not along
    // the nodes (other outputs are read) or τ.
    let key = |tau: f64, lambda: f64, order: i64, nodes: &str| {
        points
            .iter()
            .find(|p| {
                p.spec.timing.tau == tau
                    && p.values
                        .iter()
                        .any(|(k, v)| k == "readout.lambda" && v.as_float() == Some(lambda))
                    && p.values.iter().any(|(k, v)| {
                        k == "task.0.parameters.order" && v.as_integer() == Some(order)
                    })
                    && p.spec.readout.nodes[0] == nodes
            })
            .unwrap()
            .simulation_key()
    };
    let base = key(0.5, 1e-6, 2, "y");
    assert_eq!(base, key(0.5, 1e-3, 2, "y"));
    assert_eq!(base, key(0.5, 1e-3, 3, "y"));
    assert_ne!(base, key(0.5, 1e-6, 2, "taps[0..2]"));
    assert_ne!(base, key(1.0, 1e-6, 2, "y"));
    assert!(super::sweep::reads_only("readout.noise.relative"));
    assert!(!super::sweep::reads_only("readouts.x") && !super::sweep::reads_only("timing.tau"));
}

/// A scenario around the delay line with `section` as its `[capacity]`.
fn parse_capacity(section: &str) -> Result<Scenario, String> {
    let text = format!(
        "seed = 1\n[model]\nplugin = \"delay-line\"\n[input]\nplugin = \"random-input\"\n\
         [drive]\ninputs = [\"u\"]\namplitude = 1.0\n[timing]\ntau = 1.0\n[readout]\nnodes = [\"y\"]\n\
         [phases]\nwashout = 50\ntrain = 100\neval = 100\n[[task]]\nplugin = \"narma\"\n[capacity]\n{section}\n"
    );
    Scenario::parse(std::path::Path::new("s.toml"), &text).map_err(|e| e.to_string())
}

#[test]
fn bad_capacity_values_are_located_errors() {
    assert!(parse_capacity("max_degree = 3\nwindows = [40, 10]").is_ok());
    for (section, want) in [
        ("max_degree = 0", "s.toml:20:14: key 'capacity.max_degree': must be in 1..=12, got 0"),
        ("windows = [40, 60]", "key 'capacity.windows.1': a delay window of 60 steps reaches before the run: the washout has only 50 steps"),
        ("windows = []", "key 'capacity.windows': list at least one delay window"),
        ("p_value = 1.5", "key 'capacity.p_value': must be in (0, 1), got 1.5"),
        ("threshold = \"fdr\"", "key 'capacity.threshold': unknown value `fdr`, expected one of `chi2`, `surrogate`, `robust`"),
        ("threshold = \"surrogate\"\nsurrogates = 0", "key 'capacity.surrogates': must be in 1..=100000, got 0"),
        ("patience = 0", "key 'capacity.patience': must be at least 1"),
        ("max_degree = 12\nwindows = [50]", "key 'capacity.windows': these windows hold"),
        ("degree = 3", "key 'capacity.degree': unknown key `degree`"),
    ] {
        let e = parse_capacity(section).expect_err(section);
        assert!(e.contains(want), "{section}: {e}");
    }
}
