//! The `mjgrasp` command line, subcommand by subcommand over the library (options in
//! [`options`]). The binary (`src/main.rs`) and the Python package's `python -m mjgrasp` both run
//! [`main`]; they differ only in how a decomposition's child process is started. Exit status: 0
//! when everything asked for was done, 1 when some objects failed (the others' results are kept),
//! 2 when nothing was done or the command itself was wrong.

pub mod options;

use std::ffi::OsString;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow};
use clap::Parser;

use mjgrasp::batch::evaluate;
use mjgrasp::geometry::cache::{HullCache, default_cache_dir};
use mjgrasp::geometry::decomposition::{Decomposer, DecompositionParams, Isolation};
use mjgrasp::inputs::manifest::GraspSets;
use mjgrasp::outcome::Outcome;
use mjgrasp::protocol::Protocol;
use mjgrasp::replay::page::PageRequest;
use mjgrasp::report::HTML_FILE;
use mjgrasp::report::paper::{ModelRow, ModelRun, Table, write_tables};
use mjgrasp::report::plots::{PlotData, SvgPlot, svg_plots, write_plots};
use mjgrasp::report::summary::RunSummary;
use mjgrasp::spec::{ProtocolSource, RunSpec, SpecError, choose_gripper, grasp_format, resolve_objects};

use options::{Cli, CliNames, Command, DecompositionArgs, EvalArgs, ExportSceneArgs, HtmlArgs, HullsArgs, PrepareArgs, ReplayArgs, SceneArgs, default_threads};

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

fn decomposition(args: &DecompositionArgs) -> Result<DecompositionParams> {
    args.params().map_err(anyhow::Error::msg)
}

/// `worker` starts a decomposition's child process (this binary, or Python's `mjgrasp._worker`),
/// which may use `cores` threads.
fn decomposer(args: &DecompositionArgs, cache: Option<PathBuf>, worker: &Isolation, cores: usize) -> Result<Decomposer> {
    Ok(Decomposer::new(decomposition(args)?, worker.clone(), HullCache::new(cache.or_else(default_cache_dir)), cores))
}

fn protocol(name: &str) -> Result<Protocol> {
    Protocol::preset(name).ok_or_else(|| anyhow!("unknown protocol {name}"))
}

fn eval(args: EvalArgs, worker: &Isolation) -> Result<Outcome> {
    let spec = RunSpec {
        dataset: args.dataset,
        objects: args.objects.into_iter().chain(args.mesh).collect(),
        subset: args.subset,
        density: args.density,
        grasps: args.grasps,
        manifest: args.manifest,
        format: args.format.map(Into::into),
        convention: args.convention,
        gripper: args.gripper.gripper,
        force_gripper: args.gripper.force_gripper,
        protocol: args.protocol_file.map_or(ProtocolSource::Preset(args.protocol), ProtocolSource::File),
        engine: args.engine.parse()?,
        decomposition: decomposition(&args.decomposition)?,
        threads: Some(args.threads),
        seed: args.seed,
        sample: args.sample,
        emd: args.emd.params(),
        shard: args.shard,
        step_budget: args.step_budget,
        cache: args.cache,
        isolation: worker.clone(),
        quiet: args.quiet,
        ..RunSpec::new(args.out)
    };
    let mut outcome: Option<Outcome> = None;
    for options in spec.runs()? {
        let summary = evaluate(&options)?;
        out!("{}", summary.human());
        outln!("results: {}", options.out_dir.display());
        let mut done = summary.outcome();
        if args.html.html {
            done = done.and(run_page(&options.out_dir, summary, &args.html, options.cache_dir.clone(), worker)?);
        }
        outcome = Some(outcome.map_or(done, |o| o.and(done)));
    }
    Ok(outcome.unwrap_or(Outcome::Nothing))
}

/// `eval --html`: the run's own page, `report.html` in its folder.
fn run_page(dir: &Path, summary: RunSummary, html: &HtmlArgs, cache: Option<PathBuf>, worker: &Isolation) -> Result<Outcome> {
    if summary.objects.is_empty() {
        eprintln!("mjgrasp: warning: {}: no report.html, nothing was evaluated", dir.display());
        return Ok(Outcome::Nothing);
    }
    let run = ModelRun::parse(&dir.to_string_lossy());
    let row = ModelRow::of(&run, &summary)?;
    let table = Table::new(vec![row.clone()], Vec::new(), false);
    let (runs, summaries) = (vec![run], vec![summary]);
    let plots = svg_plots(&PlotData::read(&runs, &summaries, vec![row])?)?;
    write_page(&runs, &summaries, &table, &plots, &dir.join(HTML_FILE), html, cache, worker)
}

/// Writes the HTML page and says what it holds; replays that could not be made make the
/// command's outcome partial.
#[allow(clippy::too_many_arguments)]
fn write_page(
    runs: &[ModelRun],
    summaries: &[RunSummary],
    table: &Table,
    plots: &[SvgPlot],
    out: &Path,
    html: &HtmlArgs,
    cache: Option<PathBuf>,
    worker: &Isolation,
) -> Result<Outcome> {
    let request = PageRequest { runs, summaries, table, plots, out, replays: html.replays, cache };
    let written = mjgrasp::replay::page::write_page(&request, worker)?;
    for note in &written.notes {
        eprintln!("mjgrasp: warning: {note}");
    }
    outln!("page: {} ({:.1} MB, {})", out.display(), written.bytes as f64 / 1e6, mjgrasp::notice::plural(written.replays, "replay"));
    Ok(if written.notes.is_empty() { Outcome::Complete } else { Outcome::Partial })
}

fn prepare(args: PrepareArgs, worker: &Isolation) -> Result<Outcome> {
    use mjgrasp::prepare::{PrepareOptions, prepare};
    let (root, objects) = resolve_objects(args.dataset.clone(), args.objects.clone())?;
    let dir = args.cache.or_else(default_cache_dir).context("no cache folder: pass --cache DIR (or set MJGRASP_CACHE)")?;
    let threads = mjgrasp::spec::threads(Some(args.threads))?;
    mjgrasp::notice::set_quiet(args.quiet);
    let options = PrepareOptions {
        dataset_root: root,
        objects: mjgrasp::shard::select(args.shard, &objects),
        threads,
        density: mjgrasp::geometry::mass::ACRONYM_DENSITY,
        decomposer: decomposer(&args.decomposition, Some(dir.clone()), worker, threads)?,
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
        "{} ({} failed) in {:.1} s on {}; per-object times sum to {:.1} s (speed-up {:.2}); cache {}",
        mjgrasp::notice::plural(totals.objects, "object"),
        totals.failed,
        totals.wall_seconds,
        mjgrasp::notice::plural(options.threads, "thread"),
        totals.object_seconds,
        totals.object_seconds / totals.wall_seconds.max(1e-9),
        dir.display()
    );
    Ok(Outcome::of(totals.objects, totals.failed))
}

fn hulls(args: HullsArgs, worker: &Isolation) -> Result<Outcome> {
    let decomposer = decomposer(&args.decomposition, args.cache, worker, mjgrasp::spec::threads(None)?)?;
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
fn write_hulls(file: &Path, root: &Path, decomposer: &Decomposer, out: &Path) -> Result<()> {
    use mjgrasp::geometry::decomposition::{Parts, hull_files};
    use mjgrasp::inputs::source::ObjectSource;
    let source = ObjectSource::read(file, root, mjgrasp::geometry::mass::ACRONYM_DENSITY)?;
    let object = mjgrasp::object::PreparedObject::load(source, decomposer)?;
    let error = object.geometry.surface_error.context("parts without a surface error")?;
    let dir = out.join(&object.source.name);
    hull_files::write_parts(&dir, &object.source.name, &decomposer.params, &Parts { hulls: object.hulls, error })?;
    outln!("{}: {} parts, excess p95 {:.2} mm, missing p95 {:.2} mm", dir.display(), object.geometry.hull_count, error.excess.p95_mm, error.missing.p95_mm);
    Ok(())
}

fn schedule(run: &Path, workers: &[usize], count: Option<usize>) -> Result<Outcome> {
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
            outln!(
                "measured: {}, wall {:.1} s, CPU {:.1} s, utilisation {:.2}",
                mjgrasp::notice::plural(t.threads, "thread"),
                t.wall_seconds,
                t.cpu_seconds,
                t.utilisation
            );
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
fn report(
    models: Vec<String>,
    runs: Option<PathBuf>,
    out: &Path,
    html: &HtmlArgs,
    cache: Option<PathBuf>,
    allow_different: bool,
    worker: &Isolation,
) -> Result<Outcome> {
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
    let rows = list.iter().zip(&summaries).map(|(run, summary)| ModelRow::of(run, summary)).collect::<Result<Vec<_>>>()?;
    let table = Table::new(rows.clone(), empty.iter().map(|(run, _)| run.name.clone()).collect(), allow_different);
    out!("{}", write_tables(&table, out)?);
    let geometry = mjgrasp::report::geometry::write_geometry_tables(&summaries, out)?;
    let data = PlotData::read(&list, &summaries, rows)?;
    let svgs = svg_plots(&data)?;
    let plots = write_plots(&svgs, out)?;
    outln!("tables: {}/table.{{md,tex,csv,json}}", out.display());
    for p in plots {
        outln!("plot: {}", p.display());
    }
    for p in geometry {
        outln!("geometry: {}", p.display());
    }
    let outcome = Outcome::of(given, empty.len());
    if !html.html {
        return Ok(outcome);
    }
    let page = write_page(&list, &summaries, &table, &svgs, &out.join(HTML_FILE), html, cache, worker)?;
    Ok(outcome.and(page))
}

#[allow(clippy::too_many_arguments)]
fn compare(
    a: &Path,
    b: &Path,
    json: Option<PathBuf>,
    list: usize,
    allow_different: bool,
    html: Option<(PathBuf, usize)>,
    cache: Option<PathBuf>,
    worker: &Isolation,
) -> Result<Outcome> {
    use mjgrasp::replay::compare_page as page;
    use mjgrasp::report::compare::{CompareOptions, compare_sides, read_side};
    let (a, b) = (read_side(a)?, read_side(b)?);
    let comparison = compare_sides(&a, &b, CompareOptions { allow_different })?;
    out!("{}", comparison.human(list));
    if let Some(path) = json {
        std::fs::write(&path, serde_json::to_vec_pretty(&comparison)?).with_context(|| format!("{}: cannot write", path.display()))?;
    }
    let Some((out, replays)) = html else { return Ok(Outcome::Complete) };
    let request = page::ComparePageRequest { comparison: &comparison, a: &a, b: &b, out: &out, replays, cache };
    let written = page::write_compare_page(&request, worker)?;
    for note in &written.notes {
        eprintln!("mjgrasp: {note}");
    }
    outln!("page: {} ({} replays, {:.1} MB)", out.display(), written.replays, written.bytes as f64 / 1e6);
    Ok(Outcome::Complete)
}

fn scene(args: SceneArgs, worker: &Isolation) -> Result<Outcome> {
    use mjgrasp::export::{SceneRequest, export_scene};
    let (dataset, _) = resolve_objects(args.dataset, vec![args.object.clone()])?;
    let grasps = match &args.grasps {
        Some(file) => Some(GraspSets::for_object(&args.object, file.clone(), grasp_format(file, args.format.map(Into::into))?, args.convention.as_deref())?),
        None => None,
    };
    let hand = choose_gripper(args.gripper.as_deref(), grasps.as_ref(), true)?.gripper;
    let request = SceneRequest { object: &args.object, dataset: &dataset, grasps: grasps.as_ref(), grasp: args.grasp };
    let protocol = hand.runs(protocol(&args.protocol)?);
    let written = export_scene(&request, &protocol, &hand, &args.out, &decomposer(&args.decomposition, args.cache, worker, mjgrasp::spec::threads(None)?)?)?;
    outln!("{}", written.display());
    Ok(Outcome::Complete)
}

fn export_scene(args: ExportSceneArgs, worker: &Isolation) -> Result<Outcome> {
    use mjgrasp::export::neutral::{ExportRequest, export_neutral_scene};
    let scene = args.scene;
    let (dataset, _) = resolve_objects(scene.dataset, vec![scene.object.clone()])?;
    let grasps = match &scene.grasps {
        Some(file) => Some(GraspSets::for_object(&scene.object, file.clone(), grasp_format(file, scene.format.map(Into::into))?, scene.convention.as_deref())?),
        None => None,
    };
    let hand = choose_gripper(scene.gripper.as_deref(), grasps.as_ref(), true)?.gripper;
    let protocol = hand.runs(protocol(&scene.protocol)?);
    let request = ExportRequest {
        object: &scene.object,
        dataset: &dataset,
        grasps: grasps.as_ref(),
        sample: args.sample,
        seed: args.seed,
        density: mjgrasp::geometry::mass::ACRONYM_DENSITY,
        step_budget: mjgrasp::batch::DEFAULT_STEP_BUDGET,
        engine: args.engine.parse()?,
    };
    let decomposer = decomposer(&scene.decomposition, scene.cache, worker, mjgrasp::spec::threads(None)?)?;
    let (path, count) = export_neutral_scene(&request, &protocol, &hand, &scene.out, &decomposer)?;
    outln!("{} ({count} trials)", path.display());
    Ok(Outcome::Complete)
}

fn replay(args: ReplayArgs, worker: &Isolation) -> Result<Outcome> {
    if !(args.fps.is_finite() && args.fps > 0.0) {
        anyhow::bail!("--fps {}: must be a positive number of frames per second", args.fps);
    }
    let stem = mjgrasp::inputs::dataset::object_stem(&args.object);
    let out = args.out.unwrap_or_else(|| args.run.join("replays").join(format!("{stem}-{}.glb", args.grasp)));
    if let Some(dir) = out.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create", dir.display()))?;
    }
    let request = mjgrasp::replay::ReplayRequest {
        run: &args.run,
        object: &args.object,
        dataset: args.dataset.as_deref(),
        grasp: args.grasp,
        out: &out,
        fps: args.fps,
        cache: args.cache,
    };
    let replayed = mjgrasp::replay::replay(&request, worker)?;
    let verdict = mjgrasp::replay::verdict(replayed.record.success, &replayed.record.failed_stage);
    outln!("{}: {} frames over {:.2} s; {verdict}, as recorded", out.display(), replayed.frames, replayed.seconds);
    Ok(Outcome::Complete)
}

fn demo(out: &Path, grasps: usize, seed: u64, models: bool) -> Result<Outcome> {
    if models {
        let manifest = mjgrasp::demo::models::write_demo_models(out, grasps, seed, default_threads(), default_cache_dir())?;
        mjgrasp::demo::write_mesh_only_object(out, grasps, seed)?;
        // The manifest alone, so that a script can take it from stdout.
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

fn run(cli: Cli, worker: &Isolation) -> Result<Outcome> {
    match cli.command {
        Command::Eval(args) => eval(*args, worker),
        Command::Prepare(args) => prepare(args, worker),
        Command::Hulls(args) => hulls(args, worker),
        Command::DecomposeWorker { request, response } => {
            mjgrasp::geometry::decomposition::child::serve(&request, &response)?;
            Ok(Outcome::Complete)
        }
        Command::Schedule { run, workers, objects } => schedule(&run, &workers, objects),
        Command::Scene(args) => scene(args, worker),
        Command::ExportScene(args) => export_scene(args, worker),
        Command::Replay(args) => replay(args, worker),
        Command::Demo { out, grasps, seed, models } => demo(&out, grasps, seed, models),
        Command::Merge { shards, out } => {
            let summary = mjgrasp::merge::merge(&shards, &out)?;
            out!("{}", summary.human());
            outln!("results: {}", out.display());
            Ok(summary.outcome())
        }
        Command::Report { models, runs, out, html, cache, allow_different } => report(models, runs, &out, &html, cache, allow_different, worker),
        Command::Compare { a, b, json, list, allow_different, html, replays, cache } => {
            compare(&a, &b, json, list, allow_different, html.map(|out| (out, replays)), cache, worker)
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

/// Runs the command line `args` (the program's name first) and returns its exit status; `worker`
/// starts decompositions' child processes.
pub fn main(args: impl IntoIterator<Item = OsString>, worker: &Isolation) -> u8 {
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { Outcome::Nothing.exit_code() } else { 0 };
        }
    };
    let nothing_done = cli.command.nothing_done();
    match run(cli, worker) {
        Ok(outcome) => {
            match outcome {
                Outcome::Complete => {}
                Outcome::Partial => eprintln!("mjgrasp: some of the work failed (said above); the rest is written"),
                Outcome::Nothing => eprintln!("mjgrasp: error: {nothing_done}"),
            }
            outcome.exit_code()
        }
        Err(e) => {
            eprintln!("mjgrasp: error: {}", describe(&e));
            Outcome::Nothing.exit_code()
        }
    }
}
