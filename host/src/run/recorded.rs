//! Recordings analysed in place of a simulated body (`[data]`, `physrc
//! analyse`; docs/recordings.md): each file is one trial whose
//! input and node columns take the place of the simulation, the task
//! plugins compute the targets from the recorded input, and the readout,
//! scores, capacity analysis and output folder are those of `physrc run`
//! (docs/architecture.md, "Data flow of a run"), so `report`, `compare`
//! and `merge` work on the result. The file formats are `crate::recorded`.

use crate::recorded::{table, Recording, Selection, Table};

use crate::experiment::{
    failed_record, plan_tasks, score_trial, task_targets, Layout, TaskPlan, TrialData,
    TrialOutcome, TrialRecord,
};
use crate::plugin::SearchPath;
use crate::readout::RidgeOptions;
use crate::run::output::{self, OutputDir};
use crate::run::{RunOptions, RunSummary};
use crate::scenario::{DataSpec, Point, Scenario};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// The recording files `data.file` names, relative to `base`, with `*` and
/// `?` in a file name matched against its folder (sorted, so the trial
/// order does not depend on the file system).
pub fn files(data: &DataSpec, base: &Path) -> Result<Vec<PathBuf>, String> {
    let mut files = Vec::new();
    for pattern in data.file.patterns() {
        let path = base.join(&pattern);
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if !name.contains(['*', '?']) {
            if !path.is_file() {
                return Err(format!("'{pattern}': no such file ({})", path.display()));
            }
            files.push(path);
            continue;
        }
        let dir = path.parent().unwrap_or(base);
        let mut found: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(|e| format!("'{pattern}': cannot list {}: {e}", dir.display()))?
            .filter_map(|e| e.ok())
            .filter(|e| table::glob(&name, &e.file_name().to_string_lossy()))
            .map(|e| e.path())
            .filter(|p| p.is_file())
            .collect();
        if found.is_empty() {
            return Err(format!("'{pattern}': no file matches in {}", dir.display()));
        }
        found.sort();
        files.extend(found);
    }
    Ok(files)
}

/// A grid point of a `[data]` scenario, resolved: its tasks, λ and the
/// recordings of its trials.
struct DataPlan {
    tasks: Vec<TaskPlan>,
    readout: RidgeOptions,
    spec: crate::scenario::ScenarioSpec,
    recordings: Vec<(PathBuf, Recording)>,
}

impl DataPlan {
    fn layout<'a>(&'a self, node_names: &'a [String]) -> Layout<'a> {
        Layout {
            spec: &self.spec,
            node_names,
            tasks: &self.tasks,
        }
    }
}

/// Loads and checks every recording of `point`; `tables` caches files read
/// for earlier points.
fn plan_point(
    scenario: &Scenario,
    point: &Point,
    search: &SearchPath,
    tables: &mut BTreeMap<PathBuf, Table>,
) -> anyhow::Result<DataPlan> {
    let (tasks, readout) = plan_tasks(scenario, point, search)?;
    let data = point
        .spec
        .data
        .as_ref()
        .expect("a [data] scenario's points have [data]");
    let key = |k: &str| scenario.override_key(k, &point.values);
    let files = files(data, &scenario.dir()).map_err(|e| scenario.error(&key("data.file"), e))?;
    let mut spec = point.spec.clone();
    // The samples of a step come from the recording's rows, not a timing.
    spec.timing.samples_per_step = data.samples_per_step;
    let total = spec.phases.total();
    let mut recordings = Vec::new();
    for file in files {
        if !tables.contains_key(&file) {
            tables.insert(file.clone(), Table::load(&file)?);
        }
        let table = &tables[&file];
        let selection = Selection {
            input: &data.input,
            nodes: &data.nodes,
            time: data.time.as_deref(),
            samples_per_step: data.samples_per_step as usize,
        };
        let mut recording = table::select(table, &selection)?;
        let steps = recording.u.len();
        if steps < total {
            let p = &spec.phases;
            return Err(table
                .error(
                    None,
                    None,
                    format!(
                        "{} rows hold {steps} steps (of samples_per_step = {} rows), fewer than \
                         washout + train + eval = {} + {} + {} = {total}",
                        table.rows, data.samples_per_step, p.washout, p.train, p.eval
                    ),
                )
                .into());
        }
        // Steps past the phases are not used, as a simulation stops there.
        recording.u.truncate(total);
        recording.nodes = recording.nodes.rows(0, total).into_owned();
        recordings.push((file, recording));
    }
    Ok(DataPlan {
        tasks,
        readout,
        spec,
        recordings,
    })
}

/// One recorded trial: targets from the recorded input, then the readout,
/// scores and capacity of a simulated trial.
fn run_trial(
    scenario: &Scenario,
    point: &Point,
    plan: &DataPlan,
    trial: u32,
) -> (TrialOutcome, Vec<String>) {
    let (_, recording) = &plan.recordings[trial as usize];
    let mut record = failed_record(scenario, point, trial, String::new());
    record.error = None;
    let started = Instant::now();
    let targets = match task_targets(&plan.tasks, &recording.u, plan.spec.timing.tau) {
        Ok(t) => t,
        Err(e) => {
            record.error = Some(format!("task targets failed {e}"));
            let outcome = TrialOutcome {
                record,
                data: None,
                scores: None,
            };
            return (outcome, recording.node_names.clone());
        }
    };
    record.timings.simulate_s = started.elapsed().as_secs_f64();
    let data = TrialData {
        u: recording.u.clone(),
        nodes: recording.nodes.clone(),
        targets,
        weights: Vec::new(),
        input_seed: 0,
    };
    let outcome = score_trial(&plan.spec, &plan.readout, &plan.tasks, data, record);
    (outcome, recording.node_names.clone())
}

/// `physrc run` of a `[data]` scenario: every recording of every point, on
/// `options.jobs` threads, into the output folder `run` writes.
/// Plan every point of a `[data]` scenario against its recordings, as
/// [`run`] does before its first trial (`physrc validate`).
pub fn plan_all(scenario: &Scenario, points: &[Point]) -> anyhow::Result<()> {
    let search = SearchPath::standard(Some(&scenario.dir()));
    let mut tables = BTreeMap::new();
    for p in points {
        plan_point(scenario, p, &search, &mut tables)?;
    }
    Ok(())
}

pub fn run(scenario: &Scenario, options: &RunOptions) -> anyhow::Result<RunSummary> {
    if options.shard.is_some() {
        anyhow::bail!(
            "--shard splits simulations; a [data] scenario's trials are recordings, analyse them \
             in one run"
        );
    }
    let points = scenario.points()?;
    let search = SearchPath::standard(Some(&scenario.dir()));
    let mut tables = BTreeMap::new();
    let plans: Vec<DataPlan> = points
        .iter()
        .map(|p| plan_point(scenario, p, &search, &mut tables))
        .collect::<Result<_, _>>()?;
    drop(tables);

    let out_path = options
        .output
        .clone()
        .unwrap_or_else(|| scenario.output_dir());
    let out = OutputDir::open(&out_path, scenario, options.force)?;
    let previous = output::read_log(&out_path)?;
    let done = output::finished(&previous);
    let all: Vec<(usize, u32)> = plans
        .iter()
        .enumerate()
        .flat_map(|(p, plan)| (0..plan.recordings.len() as u32).map(move |t| (p, t)))
        .collect();
    let total = all.len();
    let todo: Vec<(usize, u32)> = all
        .into_iter()
        .filter(|&(p, t)| !done.contains(&(points[p].label(), t)))
        .collect();
    let skipped = total - todo.len();

    let next = AtomicUsize::new(0);
    let shared = Mutex::new((out, Vec::<TrialRecord>::new(), None::<anyhow::Error>));
    let worker = || loop {
        let i = next.fetch_add(1, Ordering::SeqCst);
        let Some(&(p, trial)) = todo.get(i) else {
            break;
        };
        let (point, plan) = (&points[p], &plans[p]);
        let (outcome, node_names) = run_trial(scenario, point, plan, trial);
        let layout = plan.layout(&node_names);
        if crate::run::wants_dump(point, trial) {
            if let Some(data) = &outcome.data {
                if let Err(e) =
                    crate::run::dump::write_layout(&out_path, &point.label(), trial, layout, data)
                {
                    crate::say!("warning: cannot write the dump of trial {trial}: {e}");
                }
            }
        }
        crate::run::save_readout(scenario, point, trial, layout, &outcome, &out_path);
        let series = if trial == 0 {
            crate::run::series::extract_layout(layout, &outcome)
        } else {
            None
        };
        let mut guard = shared.lock().unwrap_or_else(|e| e.into_inner());
        let (out, records, error) = &mut *guard;
        if let Err(e) = out.append(&outcome.record) {
            error.get_or_insert(e);
        }
        if let Some(series) = series {
            if let Err(e) = out.append_series(&series) {
                crate::say!("warning: cannot append to {}: {e:#}", output::SERIES);
            }
        }
        if !options.quiet {
            let (file, _) = &plan.recordings[trial as usize];
            crate::say!(
                "[{}/{}] {} trial {trial} ({}): {}",
                records.len() + 1 + skipped,
                total,
                point.label(),
                file.display(),
                match &outcome.record.error {
                    None => "ok".to_string(),
                    Some(e) => format!("failed: {e}"),
                }
            );
        }
        records.push(outcome.record);
    };
    let jobs = options.jobs.max(1).min(todo.len().max(1));
    std::thread::scope(|s| {
        for _ in 0..jobs {
            s.spawn(worker);
        }
    });
    let (out, new_records, error) = shared.into_inner().unwrap_or_else(|e| e.into_inner());
    if let Some(e) = error {
        return Err(e.context(format!("writing the trial log in {}", out_path.display())));
    }
    Ok(RunSummary::new(
        out,
        out_path,
        total,
        skipped,
        previous,
        new_records,
        0,
    ))
}

#[cfg(test)]
mod tests {
    use crate::scenario::Scenario;
    use std::path::Path;

    const DATA: &str = "seed = 1\n[data]\nfile = \"r.csv\"\ninput = \"u\"\nnodes = [\"x*\"]\n\
                        [phases]\nwashout = 1\ntrain = 10\neval = 10\n[[task]]\nplugin = \"narma\"\n";

    fn error(text: &str) -> String {
        Scenario::parse(Path::new("s.toml"), text)
            .map(|_| String::new())
            .unwrap_or_else(|e| e.to_string())
    }

    #[test]
    fn a_data_scenario_needs_no_body_and_refuses_one() {
        assert_eq!(error(DATA), "");
        let with_model = format!("{DATA}[model]\nplugin = \"esn\"\n");
        let e = error(&with_model);
        assert!(
            e.contains("model") && e.contains("takes the place of"),
            "{e}"
        );
        let e = error(&DATA.replace("nodes = [\"x*\"]\n", "nodes = []\n"));
        assert!(
            e.contains("data.nodes") && e.contains("at least one"),
            "{e}"
        );
        let e = error(&DATA.replace("seed = 1\n", "seed = 1\n[sweep]\ntrials = 3\n"));
        assert!(
            e.contains("sweep.trials") && e.contains("one trial per file"),
            "{e}"
        );
        let e = error(&format!("{DATA}[readout]\nnodes = [\"y\"]\n"));
        assert!(
            e.contains("readout.nodes") && e.contains("data.nodes"),
            "{e}"
        );
    }

    #[test]
    fn a_scenario_without_data_still_needs_every_body_section() {
        let body = "seed = 1\n[model]\nplugin = \"esn\"\n[input]\nplugin = \"random-input\"\n\
                    [drive]\ninputs = [\"u\"]\namplitude = 1.0\n[timing]\ntau = 1.0\n\
                    [readout]\nnodes = [\"x\"]\n[[task]]\nplugin = \"narma\"\n";
        assert_eq!(error(body), "");
        for (section, next) in [("[model]", "[input]"), ("[drive]", "[timing]")] {
            let start = body.find(section).unwrap();
            let end = body.find(next).unwrap();
            let cut = format!("{}{}", &body[..start], &body[end..]);
            let name = section.trim_matches(['[', ']']);
            let e = error(&cut);
            assert!(e.contains(&format!("missing key `{name}`")), "{e}");
        }
        let replay = body.replace(
            "plugin = \"random-input\"",
            "plugin = \"random-input\"\nfile = \"u.csv\"\ncolumn = \"u\"",
        );
        let e = error(&replay);
        assert!(e.contains("input.file") && e.contains("not both"), "{e}");
        let e = error(&body.replace("plugin = \"random-input\"", "file = \"u.csv\""));
        assert!(e.contains("input.column"), "{e}");
    }
}
