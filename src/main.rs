//! The `mjgrasp` command line: a thin layer over the library (options in `cli.rs`).

mod cli;

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, anyhow};
use clap::Parser;

use mjgrasp::batch::{EvalOptions, dataset_objects, evaluate, object_stem};
use mjgrasp::geometry::decomposition::default_cache_dir;
use mjgrasp::inputs::conventions::FrameConvention;
use mjgrasp::inputs::manifest::{GraspSets, Subset, read_manifest};
use mjgrasp::report::paper::{ModelRow, ModelRun, write_tables};
use mjgrasp::report::plots::{PlotData, write_plots};
use mjgrasp::scene::gripper::{Gripper, read_gripper};
use mjgrasp::sim::protocol::Protocol;

use cli::{Cli, Command, EvalArgs, default_threads};

/// The bundled Franka hand, or the URDF gripper of a spec file.
fn gripper(spec: Option<&std::path::Path>) -> Result<Gripper> {
    spec.map_or(Ok(Gripper::Franka), read_gripper)
}

/// A URDF gripper closes with its own force.
fn with_grip_force(mut protocol: Protocol, gripper: &Gripper) -> Protocol {
    if let Some(force) = gripper.info().grip_force {
        protocol.grip_force = force;
    }
    protocol
}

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

fn protocol(name: &str) -> Result<Protocol> {
    Protocol::preset(name).ok_or_else(|| anyhow!("unknown protocol {name}"))
}

fn eval(args: EvalArgs) -> Result<()> {
    let mut objects = if args.objects.is_empty() { dataset_objects(&args.dataset)? } else { args.objects.clone() };
    if let Some(subset) = &args.subset {
        objects = Subset::parse(subset).select(&objects);
        if objects.is_empty() {
            anyhow::bail!("--subset {subset}: no object of {} belongs to it", args.dataset.display());
        }
    }
    let hand = gripper(args.gripper.as_deref())?;
    let chosen = match &args.protocol_file {
        Some(file) => Protocol::from_file(file)?,
        None => protocol(&args.protocol)?,
    };
    let base = EvalOptions {
        dataset_root: args.dataset.clone(),
        objects: objects.clone(),
        grasp_sets: None,
        protocol: with_grip_force(chosen, &hand),
        gripper: hand,
        threads: args.threads.max(1),
        seed: args.seed,
        sample: args.sample,
        emd: args.emd.params(),
        shard: args.shard,
        step_budget: args.step_budget,
        out_dir: args.out.clone(),
        cache_dir: args.cache.clone().or_else(default_cache_dir),
        decomposition: args.decomposition.params(),
        quiet: args.quiet,
    };
    // One run per model: each into its own folder, over the objects it has grasps for.
    let runs: Vec<EvalOptions> = match (&args.grasps, &args.manifest) {
        (Some(file), _) => {
            let [object] = objects.as_slice() else { anyhow::bail!("--grasps evaluates one object: name exactly one OBJECT.h5") };
            let files = [(object_stem(object), file.clone())].into();
            let convention = args.convention.as_deref().map(FrameConvention::read).transpose()?;
            vec![EvalOptions { grasp_sets: Some(GraspSets { format: args.format, convention, files }), ..base }]
        }
        (None, Some(manifest)) => base
            .for_models(read_manifest(manifest)?, args.subset.is_none())
            .with_context(|| format!("manifest {}", manifest.display()))?,
        (None, None) => vec![base],
    };
    for options in &runs {
        let summary = evaluate(options)?;
        out!("{}", summary.human());
        outln!("results: {}", options.out_dir.display());
    }
    Ok(())
}

fn report(models: Vec<String>, runs: Option<PathBuf>, out: &std::path::Path) -> Result<()> {
    let mut list: Vec<ModelRun> = models.iter().map(|m| ModelRun::parse(m)).collect();
    if let Some(dir) = runs {
        list.extend(ModelRun::discover(&dir)?);
    }
    if list.is_empty() {
        anyhow::bail!("report needs model runs: name=folder arguments or --runs DIR");
    }
    let rows = list.iter().map(ModelRow::of).collect::<Result<Vec<_>>>()?;
    out!("{}", write_tables(&rows, out)?);
    let plots = write_plots(&PlotData::read(&list, rows)?, out)?;
    outln!("tables: {}/table.{{md,tex,csv,json}}", out.display());
    for p in plots {
        outln!("plot: {}", p.display());
    }
    Ok(())
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Eval(args) => eval(args),
        Command::Scene(args) => {
            let dataset = match args.dataset {
                Some(d) => d,
                None => args.object.parent().and_then(|p| p.parent()).map(PathBuf::from).context("cannot infer --dataset")?,
            };
            let hand = gripper(args.gripper.as_deref())?;
            let written = mjgrasp::scene::export::export_scene(
                &args.object,
                &dataset,
                args.grasp,
                &with_grip_force(protocol(&args.protocol)?, &hand),
                &hand,
                &args.out,
                args.cache.or_else(default_cache_dir).as_deref(),
            )?;
            outln!("{}", written.display());
            Ok(())
        }
        Command::Demo { out, grasps, seed, models } => {
            if models {
                let manifest = mjgrasp::demo::models::write_demo_models(&out, grasps, seed, &protocol("lift")?, default_threads(), default_cache_dir())?;
                outln!("{}", manifest.display());
                return Ok(());
            }
            for h5 in mjgrasp::demo::write_demo_dataset(&out, grasps, seed)? {
                outln!("{}", h5.display());
            }
            Ok(())
        }
        Command::Merge { shards, out } => {
            let summary = mjgrasp::merge::merge(&shards, &out)?;
            out!("{}", summary.human());
            outln!("results: {}", out.display());
            Ok(())
        }
        Command::Report { models, runs, out } => report(models, runs, &out),
        Command::Compare { a, b, json, list } => {
            let comparison = mjgrasp::report::compare::compare(&a, &b)?;
            out!("{}", comparison.human(list));
            if let Some(path) = json {
                std::fs::write(&path, serde_json::to_vec_pretty(&comparison)?).with_context(|| format!("{}: cannot write", path.display()))?;
            }
            Ok(())
        }
        Command::Protocol { name } => {
            outln!("{}", serde_json::to_string_pretty(&protocol(&name)?)?);
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("mjgrasp: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
