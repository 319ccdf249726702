//! The `mjgrasp` command line: a thin layer over the library (options in `cli.rs`). Exit status:
//! 0 when everything asked for was done, 1 when some objects failed (the others' results are
//! kept), 2 when nothing was done or the command itself was wrong.

mod cli;

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, anyhow};
use clap::Parser;

use mjgrasp::batch::evaluate;
use mjgrasp::geometry::cache::{HullCache, default_cache_dir};
use mjgrasp::geometry::decomposition::{Decomposer, DecompositionParams, Isolation};
use mjgrasp::inputs::manifest::GraspSets;
use mjgrasp::outcome::Outcome;
use mjgrasp::protocol::Protocol;
use mjgrasp::report::paper::{ModelRow, ModelRun, write_tables};
use mjgrasp::report::plots::{PlotData, write_plots};
use mjgrasp::spec::{ProtocolSource, RunSpec, SpecError, choose_gripper, grasp_format, resolve_objects};

use cli::{Cli, CliNames, Command, DecompositionArgs, EvalArgs, HullsArgs, PrepareArgs, default_threads};

/// Writes to stdout; a closed pipe (`mjgrasp … | head`) ends the program quietly instead of panicking.
fn write_stdout(args: std::fmt::Arguments) {
    use std::io::Write;
    if let Err(e) = std::io::stdout().write_fmt(args) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("mjgrasp: cannot write to stdout: {e}");
        std::process::exit(1);
    }
}

macro_rules! out {
    ($($arg:tt)*) => { write_stdout(format_args!($($arg)*)) };
}

macro_rules! outln {
    ($($arg:tt)*) => { write_stdout(format_args!("{}\n", format_args!($($arg)*))) };
}

/// Decompositions run in child processes of this binary: an abort inside a backend costs one
/// object. On Linux `/proc/self/exe` runs this very image, even if the file was replaced since
/// (a rebuild or an upgrade during a long run).
fn isolation() -> Result<Isolation> {
    let own_image = PathBuf::from("/proc/self/exe");
    let program = if own_image.exists() { own_image } else { std::env::current_exe().context("cannot find the mjgrasp executable")? };
    Ok(Isolation::ChildProcess { program, args: Vec::new() })
}

fn decomposition(args: &DecompositionArgs) -> Result<DecompositionParams> {
    args.params().map_err(anyhow::Error::msg)
}

fn decomposer(args: &DecompositionArgs, cache: Option<PathBuf>) -> Result<Decomposer> {
    Ok(Decomposer { params: decomposition(args)?, isolation: isolation()?, cache: HullCache::new(cache.or_else(default_cache_dir)) })
}

fn protocol(name: &str) -> Result<Protocol> {
    Protocol::preset(name).ok_or_else(|| anyhow!("unknown protocol {name}"))
}

fn eval(args: EvalArgs) -> Result<Outcome> {
    let spec = RunSpec {
        dataset: args.dataset,
        objects: args.objects.into_iter().chain(args.mesh).collect(),
        subset: args.subset,
        density: args.density,
        grasps: args.grasps,
        manifest: args.manifest,
        format: args.format,
        convention: args.convention,
        gripper: args.gripper.gripper,
        force_gripper: args.gripper.force_gripper,
        protocol: args.protocol_file.map_or(ProtocolSource::Preset(args.protocol), ProtocolSource::File),
        decomposition: decomposition(&args.decomposition)?,
        threads: Some(args.threads),
        seed: args.seed,
        sample: args.sample,
        emd: args.emd.params(),
        shard: args.shard,
        step_budget: args.step_budget,
        cache: args.cache,
        isolation: isolation()?,
        quiet: args.quiet,
        ..RunSpec::new(args.out)
    };
    let mut outcome: Option<Outcome> = None;
    for options in spec.runs()? {
        let summary = evaluate(&options)?;
        out!("{}", summary.human());
        outln!("results: {}", options.out_dir.display());
        outcome = Some(outcome.map_or(summary.outcome(), |o| o.and(summary.outcome())));
    }
    Ok(outcome.unwrap_or(Outcome::Nothing))
}

fn prepare(args: PrepareArgs) -> Result<Outcome> {
    use mjgrasp::prepare::{PrepareOptions, prepare};
    let (root, objects) = resolve_objects(args.dataset.clone(), args.objects.clone())?;
    let dir = args.cache.or_else(default_cache_dir).context("no cache folder: pass --cache DIR (or set MJGRASP_CACHE)")?;
    let options = PrepareOptions {
        dataset_root: root,
        objects: mjgrasp::shard::select(args.shard, &objects),
        threads: mjgrasp::spec::threads(Some(args.threads))?,
        density: mjgrasp::geometry::mass::ACRONYM_DENSITY,
        decomposer: decomposer(&args.decomposition, Some(dir.clone()))?,
    };
    outln!(
        "{:<64} {:>8} {:>5} {:>9} {:>27} {:>27} {:>8}",
        "object",
        "seconds",
        "parts",
        "vol.ratio",
        "excess mm p50/p95/max >1mm",
        "missing mm p50/p95/max >1mm",
        "parts"
    );
    let figures = |d: &mjgrasp::geometry::surface_error::Distances| format!("{:.2}/{:.2}/{:.1} {:.0}%", d.p50_mm, d.p95_mm, d.max_mm, 100.0 * d.beyond_1mm);
    let totals = prepare(&options, |result| match result {
        Ok(r) => {
            let error = r.geometry.surface_error.as_ref();
            outln!(
                "{:<64} {:>8.2} {:>5} {:>9.3} {:>27} {:>27} {:>8}",
                r.object,
                r.seconds,
                r.geometry.hull_count,
                r.geometry.hull_volume_ratio,
                error.map_or("-".into(), |e| figures(&e.excess)),
                error.map_or("-".into(), |e| figures(&e.missing)),
                if r.cached { "cached" } else { "computed" }
            )
        }
        Err((object, e)) => eprintln!("error: {object}: {e:#}"),
    })?;
    outln!(
        "{} objects ({} failed) in {:.1} s on {} threads; per-object times sum to {:.1} s (speed-up {:.2}); cache {}",
        totals.objects,
        totals.failed,
        totals.wall_seconds,
        options.threads,
        totals.object_seconds,
        totals.object_seconds / totals.wall_seconds.max(1e-9),
        dir.display()
    );
    Ok(Outcome::of(totals.objects, totals.failed))
}

fn hulls(args: HullsArgs) -> Result<Outcome> {
    let decomposer = decomposer(&args.decomposition, args.cache)?;
    let (root, objects) = resolve_objects(args.dataset.clone(), args.objects.clone())?;
    let mut failed = 0;
    for file in &objects {
        if let Err(e) = write_hulls(file, &root, &decomposer, &args.out) {
            eprintln!("mjgrasp: error: {e:#}");
            failed += 1;
        }
    }
    Ok(Outcome::of(objects.len(), failed))
}

/// One object's parts as OBJ files with their index, into `out/<object>/`.
fn write_hulls(file: &std::path::Path, root: &std::path::Path, decomposer: &Decomposer, out: &std::path::Path) -> Result<()> {
    use mjgrasp::geometry::decomposition::{Parts, hull_files};
    use mjgrasp::inputs::object::ObjectSource;
    let source = ObjectSource::read(file, root, mjgrasp::geometry::mass::ACRONYM_DENSITY)?;
    let object = mjgrasp::object::PreparedObject::load(source, decomposer)?;
    let error = object.geometry.surface_error.context("parts without a surface error")?;
    let dir = out.join(&object.source.name);
    hull_files::write_parts(&dir, &object.source.name, &decomposer.params, &Parts { hulls: object.hulls, error })?;
    outln!("{}: {} parts, excess p95 {:.2} mm, missing p95 {:.2} mm", dir.display(), object.geometry.hull_count, error.excess.p95_mm, error.missing.p95_mm);
    Ok(())
}

fn schedule(run: &std::path::Path, workers: &[usize], count: Option<usize>) -> Result<Outcome> {
    use mjgrasp::pipeline::model::{per_object, pipeline, repeat};
    let measured = mjgrasp::report::timings::read_timings(&run.join(mjgrasp::report::timings::TIMINGS_FILE))?;
    if measured.is_empty() {
        anyhow::bail!("{}: no timings recorded", run.display());
    }
    let objects = repeat(&measured, count.unwrap_or(measured.len()));
    let grasps: usize = objects.iter().map(|o| o.grasp_seconds.len()).sum();
    let prepare: f64 = objects.iter().map(|o| o.prepare_seconds).sum();
    let trials: f64 = objects.iter().flat_map(|o| &o.grasp_seconds).sum();
    let like = if objects.len() == measured.len() { String::new() } else { format!(" like its {} repeated", measured.len()) };
    outln!("{}: {} objects{like}, {grasps} grasps; preparing {prepare:.1} s, trials {trials:.1} s of work", run.display(), objects.len());
    if let Ok(text) = std::fs::read_to_string(run.join(mjgrasp::report::SUMMARY_FILE)) {
        let summary: mjgrasp::report::summary::RunSummary = serde_json::from_str(&text).context("summary.json")?;
        if let Some(t) = summary.timing {
            outln!("measured: {} threads, wall {:.1} s, CPU {:.1} s, utilisation {:.2}", t.threads, t.wall_seconds, t.cpu_seconds, t.utilisation);
        }
    }
    outln!("{:>8} {:>14} {:>12} {:>16} {:>12}", "workers", "pipeline wall", "utilisation", "per-object wall", "utilisation");
    for &n in workers {
        let (new, old) = (pipeline(&objects, n), per_object(&objects, n));
        outln!("{n:>8} {:>12.1} s {:>12.3} {:>14.1} s {:>12.3}", new.wall_seconds, new.utilisation, old.wall_seconds, old.utilisation);
    }
    Ok(Outcome::Complete)
}

/// The tables and plots of the model runs that evaluated something; runs that evaluated nothing
/// are named and left out, never shown as 0 %.
fn report(models: Vec<String>, runs: Option<PathBuf>, out: &std::path::Path) -> Result<Outcome> {
    let mut list: Vec<ModelRun> = models.iter().map(|m| ModelRun::parse(m)).collect();
    if let Some(dir) = runs {
        list.extend(ModelRun::discover(&dir)?);
    }
    if list.is_empty() {
        anyhow::bail!("report needs model runs: name=folder arguments or --runs DIR");
    }
    let given = list.len();
    let summaries = list.iter().map(|run| run.summary()).collect::<Result<Vec<_>>>()?;
    let (kept, empty): (Vec<_>, Vec<_>) = list.into_iter().zip(summaries).partition(|(_, s)| !s.objects.is_empty());
    for (run, summary) in &empty {
        eprintln!("mjgrasp: warning: model {}: nothing evaluated ({} objects failed): left out of the report", run.name, summary.errors.len());
    }
    if kept.is_empty() {
        anyhow::bail!("no model run evaluated any object: nothing to report");
    }
    let (list, summaries): (Vec<ModelRun>, Vec<_>) = kept.into_iter().unzip();
    let rows = list.iter().map(ModelRow::of).collect::<Result<Vec<_>>>()?;
    out!("{}", write_tables(&rows, out)?);
    let geometry = mjgrasp::report::geometry::write_geometry_tables(&summaries, out)?;
    let plots = write_plots(&PlotData::read(&list, rows)?, out)?;
    outln!("tables: {}/table.{{md,tex,csv,json}}", out.display());
    for p in plots {
        outln!("plot: {}", p.display());
    }
    for p in geometry {
        outln!("geometry: {}", p.display());
    }
    Ok(Outcome::of(given, empty.len()))
}

fn scene(args: cli::SceneArgs) -> Result<Outcome> {
    use mjgrasp::export::{SceneRequest, export_scene};
    let (dataset, _) = resolve_objects(args.dataset, vec![args.object.clone()])?;
    let grasps = match &args.grasps {
        Some(file) => Some(GraspSets::for_object(&args.object, file.clone(), grasp_format(file, args.format)?, args.convention.as_deref())?),
        None => None,
    };
    let hand = choose_gripper(args.gripper.as_deref(), grasps.as_ref(), true)?.gripper;
    let request = SceneRequest { object: &args.object, dataset: &dataset, grasps: grasps.as_ref(), grasp: args.grasp };
    let protocol = hand.runs(protocol(&args.protocol)?);
    let written = export_scene(&request, &protocol, &hand, &args.out, &decomposer(&args.decomposition, args.cache)?)?;
    outln!("{}", written.display());
    Ok(Outcome::Complete)
}

fn demo(out: &std::path::Path, grasps: usize, seed: u64, models: bool) -> Result<Outcome> {
    if models {
        let manifest = mjgrasp::demo::models::write_demo_models(out, grasps, seed, default_threads(), default_cache_dir())?;
        outln!("{}", manifest.display());
        return Ok(Outcome::Complete);
    }
    for h5 in mjgrasp::demo::write_demo_dataset(out, grasps, seed)? {
        outln!("{}", h5.display());
    }
    let (spec, yaml) = mjgrasp::demo::write_mesh_only_object(out, grasps, seed)?;
    outln!("{}\n{}", spec.display(), yaml.display());
    Ok(Outcome::Complete)
}

fn run(cli: Cli) -> Result<Outcome> {
    match cli.command {
        Command::Eval(args) => eval(args),
        Command::Prepare(args) => prepare(args),
        Command::Hulls(args) => hulls(args),
        Command::DecomposeWorker { request, response } => {
            mjgrasp::geometry::decomposition::child::serve(&request, &response)?;
            Ok(Outcome::Complete)
        }
        Command::Schedule { run, workers, objects } => schedule(&run, &workers, objects),
        Command::Scene(args) => scene(args),
        Command::Demo { out, grasps, seed, models } => demo(&out, grasps, seed, models),
        Command::Merge { shards, out } => {
            let summary = mjgrasp::merge::merge(&shards, &out)?;
            out!("{}", summary.human());
            outln!("results: {}", out.display());
            Ok(summary.outcome())
        }
        Command::Report { models, runs, out } => report(models, runs, &out),
        Command::Compare { a, b, json, list } => {
            let comparison = mjgrasp::report::compare::compare(&a, &b)?;
            out!("{}", comparison.human(list));
            if let Some(path) = json {
                std::fs::write(&path, serde_json::to_vec_pretty(&comparison)?).with_context(|| format!("{}: cannot write", path.display()))?;
            }
            Ok(if comparison.matched == 0 { Outcome::Nothing } else { Outcome::Complete })
        }
        Command::Protocol { name } => {
            outln!("{}", serde_json::to_string_pretty(&protocol(&name)?)?);
            Ok(Outcome::Complete)
        }
    }
}

/// An error in the command line's words: a run specification's names the flags.
fn describe(error: &anyhow::Error) -> String {
    match error.downcast_ref::<SpecError>() {
        Some(spec) => spec.message(&CliNames),
        None => format!("{error:#}"),
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(outcome) => {
            match outcome {
                Outcome::Complete => {}
                Outcome::Partial => eprintln!("mjgrasp: some of the work failed (said above); the rest is written"),
                Outcome::Nothing => eprintln!("mjgrasp: error: nothing was evaluated"),
            }
            ExitCode::from(outcome.exit_code())
        }
        Err(e) => {
            eprintln!("mjgrasp: error: {}", describe(&e));
            ExitCode::from(Outcome::Nothing.exit_code())
        }
    }
}
