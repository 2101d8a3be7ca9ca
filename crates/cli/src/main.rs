//! `ballplate`: design the paper's controllers, run scenes on the twin, replay the paper.
//!
//! Exit codes: 0 success, 2 bad input (scene, arguments, an output place that cannot be
//! written), 1 anything else; `run`, `replay` and `sweep` stopped by SIGINT or SIGTERM exit
//! with 130 or 143 after keeping what finished (`interrupt.rs`).

mod calibrate_cmd;
mod compare_cmd;
mod design_cmd;
mod faults_cmd;
mod interrupt;
mod output;
mod parallel;
mod plot_cmd;
mod replay_cmd;
mod rig_log_cmd;
mod run_cmd;
mod scene_cmd;
mod sweep_cmd;

use ballplate_lab::overrides::Override;
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "ballplate",
    version,
    about = "A digital twin of the ball-on-plate laboratory process"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Design a controller (a preset name or a scene file) and print its gains.
    Design {
        /// p, pi, pd, pid, lqr1, lqr2, lqr3, mpc1, mpc2, mpc3, or a scene .toml
        target: String,
        /// MPC solver: `explicit` (eq. 34 and its projection, the paper's) or `qp` (also print
        /// the constrained MPC's gains). Default: the scene's `controller.solver`, else explicit.
        #[arg(long, value_name = "SOLVER", value_parser = ["explicit", "qp"])]
        solver: Option<String>,
        #[arg(long)]
        json: bool,
        /// Write the gains as a Rust source file of const tables for the firmware.
        #[arg(long, value_name = "FILE")]
        emit_rust: Option<PathBuf>,
    },
    /// Run one scene on the twin.
    Run {
        scene: PathBuf,
        #[command(flatten)]
        lab: LabArgs,
        #[arg(long, value_name = "FILE")]
        rrd: Option<PathBuf>,
        #[arg(long, value_name = "FILE")]
        csv: Option<PathBuf>,
        /// What the recording holds: `control` (the 20 Hz series) or `physics` (also the ball
        /// pose, contact force and raw panel samples of every physics step, under `physics/`
        /// on a second timeline `physics_step`). The CSV stays one row per control period.
        #[arg(long, value_name = "RATE", default_value = "control", value_parser = ["control", "physics"])]
        rate: String,
        #[arg(long)]
        seed: Option<u64>,
        #[arg(long)]
        json: bool,
        /// Processor in the loop: run the controller inside the emulated Cortex-M4 (QEMU and
        /// the firmware's `pil` image, at $BALLPLATE_PIL_ELF or firmware/target/...).
        #[arg(long)]
        pil: bool,
        /// Stream the run to a running Rerun viewer (`rerun`) at URL, by default
        /// rerun+http://127.0.0.1:9876/proxy; with --rrd the file is written as well, with the
        /// same data. No viewer listening is an error (exit 2) before the run.
        #[arg(long, value_name = "URL", num_args = 0..=1,
              default_missing_value = ballplate_record::live::DEFAULT_CONNECT_URL)]
        connect: Option<String>,
        /// Host the run for a browser: a gRPC server (--port) and the web viewer
        /// (--web-viewer-port). After the run (and its files, --rrd with the same data) it
        /// keeps serving until Ctrl-C, which ends it with exit 0.
        #[arg(long, conflicts_with = "connect")]
        serve: bool,
        /// --serve: the gRPC port (viewers connect with `rerun --connect
        /// rerun+http://HOST:PORT/proxy`).
        #[arg(long, value_name = "PORT", requires = "serve",
              default_value_t = ballplate_record::live::DEFAULT_GRPC_PORT)]
        port: u16,
        /// --serve: the web viewer's port (open http://HOST:PORT in a browser).
        #[arg(long, value_name = "PORT", requires = "serve",
              default_value_t = ballplate_record::live::DEFAULT_WEB_VIEWER_PORT)]
        web_viewer_port: u16,
        /// --serve: the address both servers listen on. By default this machine only
        /// (127.0.0.1); 0.0.0.0 (or an interface's address) serves the run to the network,
        /// where anyone who reaches the ports can open it.
        #[arg(long, value_name = "ADDR", requires = "serve",
              default_value_t = ballplate_record::live::DEFAULT_SERVE_ADDR)]
        bind: std::net::IpAddr,
    },
    /// Run every paper figure scene and print Tables 3 and 4 side by side with the paper.
    Replay {
        #[arg(long, value_name = "DIR", default_value = "out")]
        out: PathBuf,
        #[arg(long)]
        json: bool,
        /// Read the paper scenes from this folder instead of the built-in copies.
        #[arg(long, value_name = "DIR")]
        scenes: Option<PathBuf>,
        /// Parallel runs (default: the number of cores).
        #[arg(long)]
        jobs: Option<usize>,
        /// Also draw each run as `figNN_<name>.png` beside its recording.
        #[arg(long)]
        plots: bool,
        #[command(flatten)]
        lab: LabArgs,
    },
    /// Validate a scene file.
    Check {
        scene: PathBuf,
        #[command(flatten)]
        lab: LabArgs,
    },
    /// Print a scene as it runs (every default filled in), or the whole default scene with
    /// each key's unit, range and source.
    Scene {
        /// A scene file (omit with --defaults, --reference or --schema).
        #[arg(required_unless_present_any = ["defaults", "reference", "schema"])]
        scene: Option<PathBuf>,
        /// Print the default scene, every key commented with its unit, range and source.
        #[arg(long, conflicts_with_all = ["scene", "reference", "schema"])]
        defaults: bool,
        /// Comment every key of SCENE with its unit, range and meaning.
        #[arg(long, requires = "scene")]
        comments: bool,
        /// Print the reference page of every file key (scenes/README.md).
        #[arg(long, conflicts_with_all = ["scene", "schema"])]
        reference: bool,
        /// Print the JSON Schema of one kind of file: scene, sweep, calibration, plant or rigs.
        #[arg(long, value_name = "KIND", conflicts_with = "scene")]
        schema: Option<String>,
        #[command(flatten)]
        lab: LabArgs,
    },
    /// Run every fault scene of a folder and print how each controller came through (peak
    /// error, recovery, ball kept, the tick's flags) as one Markdown table.
    Faults {
        #[arg(value_name = "DIR", default_value = "scenes/faults")]
        dir: PathBuf,
        /// Also write each run's .rrd and .csv and the table (faults.md) here.
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Parallel runs (default: the number of cores).
        #[arg(long)]
        jobs: Option<usize>,
        #[command(flatten)]
        lab: LabArgs,
    },
    /// Run a grid of scene variants and seeds; one summary row per run.
    Sweep {
        sweep: PathBuf,
        #[arg(long, value_name = "DIR", default_value = "out")]
        out: PathBuf,
        #[arg(long)]
        jobs: Option<usize>,
        /// Run only every N-th point starting at I (for splitting a sweep over machines).
        #[arg(long, value_name = "I/N", value_parser = ballplate_lab::sweep::parse_shard, default_value = "0/1")]
        shard: (usize, usize),
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        lab: LabArgs,
    },
    /// Compare two or more laws on one scene over a plausible-rig set: each law's numbers,
    /// and for each pair the weighted share of rigs the one beats the other on (lower ISE),
    /// the margin's spread, the worst rig as a plant file and the keys that predict the margin.
    Compare {
        scene: PathBuf,
        /// A law: a preset with `controller.*` options (`mpc3`, `mpc3:solver=qp`,
        /// `mpc3:lag_s=[0.05,0.05],n=30`) or a policy file (`x.json`, `mpc3:policy=x.json`);
        /// at least two.
        #[arg(long = "law", value_name = "LAW", required = true)]
        laws: Vec<String>,
        /// The plausible-rig set (`ballplate rigs` writes one).
        #[arg(
            long,
            value_name = "FILE",
            default_value = "scenes/rigs/plausible.toml"
        )]
        rigs: PathBuf,
        /// Journal, compare.json, runs.csv, the worst rigs' plant files and the plots.
        #[arg(long, value_name = "DIR", default_value = "out/compare")]
        out: PathBuf,
        /// Parallel runs (default: the number of cores).
        #[arg(long)]
        jobs: Option<usize>,
        /// Fly every law on the emulated Cortex-M4 (QEMU), each in its image, in lock-step
        /// with the twin, as `run --pil` does.
        #[arg(long)]
        pil: bool,
        /// Replace one scene key of every run (after the rig's plant, before the law's keys).
        #[arg(long = "set", value_name = "KEY=VALUE", value_parser = ballplate_lab::overrides::parse)]
        overrides: Vec<Override>,
        /// Run only the runs whose index is I modulo N (one job of a batch array), into
        /// OUT/compare_I_of_N.journal.jsonl; join the shards with `--merge`.
        #[arg(long, value_name = "I/N", value_parser = ballplate_lab::sweep::parse_shard, conflicts_with = "merge")]
        shard: Option<(usize, usize)>,
        /// Run nothing: join the shards found in these folders (the same command's `--shard`
        /// runs) into the whole comparison in OUT.
        #[arg(long, value_name = "DIR", num_args = 1..)]
        merge: Vec<PathBuf>,
        /// Print compare.json instead of the table.
        #[arg(long)]
        json: bool,
    },
    /// Write the plausible-rig set a model selection implies, from its calibration reports
    /// (weights from the held-out Brier score, none for a model the paper's claims rule out,
    /// Latin-hypercube draws in the 90 % intervals).
    Rigs {
        /// Calibration reports (`*_report.json`) fitted with Table 4 held out.
        #[arg(required = true, value_name = "REPORT")]
        reports: Vec<PathBuf>,
        /// The set file to write.
        #[arg(long, value_name = "FILE")]
        out: PathBuf,
        /// Draws per plausible model.
        #[arg(long, default_value_t = 50)]
        draws: usize,
        /// Panel-noise seeds every rig runs with, comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "0,1")]
        seeds: Vec<u64>,
        /// Seed of the Latin hypercube.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Which of the paper's claims rule a model out: `ledger`, the whole ledger judged on
        /// each fitted plant (none for a model another holds every claim of and more), or
        /// `tables`, the reports' nine table claims (none for breaking one another holds).
        #[arg(long, default_value = "ledger", value_parser = ballplate_lab::compare::Rule::parse)]
        rule: ballplate_lab::compare::Rule,
    },
    /// Decode the rig's telemetry (a captured byte file or a serial device such as
    /// /dev/ttyUSB0) into a run CSV.
    RigLog {
        source: PathBuf,
        #[arg(long, value_name = "FILE")]
        csv: PathBuf,
        /// Stop after this many records (a serial device sends until it is unplugged).
        #[arg(long, value_name = "N")]
        records: Option<usize>,
    },
    /// Join the shard tables of one sweep (`sweep --shard I/N`, each with its manifest) into
    /// the table an unsharded run writes.
    SweepMerge {
        /// Folders holding `sweep_I_of_N.csv` and `sweep_I_of_N.manifest.json`.
        #[arg(required = true, value_name = "DIR")]
        dirs: Vec<PathBuf>,
        #[arg(long, value_name = "DIR", default_value = "out")]
        out: PathBuf,
    },
    /// Draw run CSVs in the layout of the paper's figures (one column each), or one metric of
    /// a sweep table against one grid key (`--x`) or two (`--x`, `--y`: a heat map).
    Plot {
        /// Run CSVs (`run --csv`, `replay`), or one sweep table with --x and --metric.
        #[arg(required = true)]
        csv: Vec<PathBuf>,
        /// The picture, .png or .svg (default: the first CSV's name with .png).
        #[arg(short = 'o', long = "out", value_name = "FILE")]
        out: Option<PathBuf>,
        /// Sweep tables: the grid key on the horizontal axis.
        #[arg(long, value_name = "KEY")]
        x: Option<String>,
        /// Sweep tables: a second grid key, for a heat map.
        #[arg(long, value_name = "KEY")]
        y: Option<String>,
        /// Sweep tables: the metric column (or `ise`, the sum of both axes, or `settled`, the
        /// share of runs that settle on both axes).
        #[arg(long, value_name = "NAME")]
        metric: Option<String>,
        /// Sweep tables: one line per seed instead of the mean ± standard deviation.
        #[arg(long)]
        per_seed: bool,
        /// A recording (.rrd) instead: draw these scalar entities against time, one panel
        /// each (e.g. `physics/ball/height_mm` of `run --rate physics`); repeatable.
        #[arg(long, value_name = "PATH")]
        entity: Vec<String>,
    },
    /// Fit one plant to a rig's observations (metric targets, recorded runs) and write it as a
    /// plant file with a report.
    Calibrate {
        /// A calibration file: the plant keys to fit with their bounds, and the observations
        /// (format: scenes/calibration/README.md).
        calibration: PathBuf,
        #[arg(long, value_name = "DIR", default_value = "out/calibration")]
        out: PathBuf,
        /// Parallel evaluations (default: the number of cores).
        #[arg(long)]
        jobs: Option<usize>,
        /// Seed of the search (swarm or CMA-ES); the same seed gives the same fit.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// No search: the report at this plant file's values of the fitted keys (re-measures a
        /// committed calibration on today's physics).
        #[arg(long, value_name = "PLANT")]
        at: Option<PathBuf>,
        /// Rank the file's `[[candidate]]` experiments by how far each would shrink the widest
        /// 90 % interval (the next run to make on the rig).
        #[arg(long)]
        suggest: bool,
        /// Start over: discard the journal an interrupted calibration left in --out (without
        /// it, the calibration goes on from where that one stopped).
        #[arg(long)]
        fresh: bool,
        /// Evaluate every candidate to its last seed, none decided early: the same fit and
        /// report but for the count of skipped runs, only slower (to check that it is so).
        #[arg(long)]
        no_prune: bool,
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        lab: LabArgs,
    },
}

/// What changes the lab of a run: a plant file and single keys.
#[derive(clap::Args)]
struct LabArgs {
    /// Replace one scene key before validation, as if the scene file said so
    /// (`--set plant.servo.lag_s=0.05`, `--set 'plant.plate.level_error_rad[1]=0.002'`);
    /// repeatable. `replay` refuses controller keys: each figure keeps its own controller.
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = ballplate_lab::overrides::parse)]
    overrides: Vec<Override>,
    /// Apply every key of a plant file (`plant.*` only, as `ballplate calibrate` writes it)
    /// before the `--set` overrides.
    #[arg(long, value_name = "FILE")]
    plant: Option<PathBuf>,
}

impl LabArgs {
    /// The plant file's keys followed by the `--set` overrides (so `--set` wins).
    fn overrides(self) -> Result<Vec<Override>, Failure> {
        let mut all = match &self.plant {
            Some(p) => {
                ballplate_lab::overrides::load_plant_file(p).map_err(|e| Failure::input(e.0))?
            }
            None => Vec::new(),
        };
        all.extend(self.overrides);
        Ok(all)
    }
}

/// An error with its exit code.
pub struct Failure {
    pub code: u8,
    pub message: String,
}

impl From<ballplate_lab::LabError> for Failure {
    /// Bad input exits 2, a stop 128 + the signal (what was kept said in the message), the
    /// rest 1.
    fn from(e: ballplate_lab::LabError) -> Self {
        match e.kind {
            ballplate_lab::ErrorKind::Input => Failure::input(e.message),
            ballplate_lab::ErrorKind::Interrupted => interrupt::failure(e.message),
            ballplate_lab::ErrorKind::Other => Failure::other(e.message),
        }
    }
}

impl Failure {
    pub fn input(message: impl Into<String>) -> Self {
        Self {
            code: 2,
            message: message.into(),
        }
    }
    pub fn other(message: impl Into<String>) -> Self {
        Self {
            code: 1,
            message: message.into(),
        }
    }
}

fn main() -> ExitCode {
    // Die quietly when the reader of stdout goes away (`ballplate replay | head`), as other
    // command-line tools do, instead of panicking on the failed write.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) if e.use_stderr() => {
            // One line, as every other bad input: clap's message without its usage block.
            let text = e.to_string();
            let message: Vec<&str> = text
                .lines()
                .map(str::trim)
                .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
                .filter(|l| !l.is_empty())
                .collect();
            let message = message.join(" ");
            eprintln!(
                "ballplate: {} (see `ballplate --help`)",
                message.trim_start_matches("error: ")
            );
            return ExitCode::from(2);
        }
        Err(e) => {
            // --help and --version.
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
    };
    if matches!(
        cli.command,
        Command::Run { .. }
            | Command::Replay { .. }
            | Command::Sweep { .. }
            | Command::Calibrate { .. }
            | Command::Compare { .. }
    ) {
        // Still one thread: the handlers are in place before any worker starts.
        interrupt::install();
    }
    let result = match cli.command {
        Command::Design {
            target,
            solver,
            json,
            emit_rust,
        } => design_cmd::run(&target, solver.as_deref(), json, emit_rust.as_deref()),
        Command::Run {
            scene,
            lab,
            rrd,
            csv,
            rate,
            seed,
            json,
            pil,
            connect,
            serve,
            port,
            web_viewer_port,
            bind,
        } => lab.overrides().and_then(|o| {
            let live = match (connect, serve) {
                (Some(url), _) => Some(ballplate_record::Live::Connect(url)),
                (None, true) => Some(ballplate_record::Live::Serve {
                    bind,
                    grpc_port: port,
                    web_port: web_viewer_port,
                }),
                (None, false) => None,
            };
            let outputs = run_cmd::Outputs {
                rrd: rrd.as_deref(),
                csv: csv.as_deref(),
                physics_rate: rate == "physics",
                live,
            };
            run_cmd::run(&scene, &o, &outputs, seed, json, pil)
        }),
        Command::Replay {
            out,
            json,
            scenes,
            jobs,
            plots,
            lab,
        } => lab
            .overrides()
            .and_then(|o| replay_cmd::run(&out, json, scenes.as_deref(), jobs, plots, &o)),
        Command::Compare {
            scene,
            laws,
            rigs,
            out,
            jobs,
            pil,
            overrides,
            shard,
            merge,
            json,
        } => {
            let elf = pil.then(ballplate_lab::pil::default_elf);
            let part = match shard {
                Some(s) => compare_cmd::Part::Shard(s),
                None if !merge.is_empty() => compare_cmd::Part::Merge(&merge),
                None => compare_cmd::Part::Whole,
            };
            compare_cmd::run(
                ballplate_lab::compare::CompareInput {
                    scene: &scene,
                    laws: &laws,
                    rigs: &rigs,
                    sets: &overrides,
                    out: &out,
                    jobs,
                    pil: elf.as_deref(),
                    own_laws: &[],
                },
                part,
                json,
            )
        }
        Command::Rigs {
            reports,
            out,
            draws,
            seeds,
            seed,
            rule,
        } => compare_cmd::rigs(
            &ballplate_lab::compare::MakeRigs {
                rule,
                reports,
                draws,
                seeds,
                seed,
            },
            &out,
        ),
        Command::RigLog {
            source,
            csv,
            records,
        } => rig_log_cmd::run(&source, &csv, records),
        Command::Check { scene, lab } => lab.overrides().and_then(|o| run_cmd::check(&scene, &o)),
        Command::Scene {
            scene,
            defaults,
            comments,
            reference,
            schema,
            lab,
        } => lab.overrides().and_then(|o| {
            let show = match (&scene, &schema) {
                _ if defaults => scene_cmd::Show::Defaults,
                _ if reference => scene_cmd::Show::Reference,
                (_, Some(kind)) => scene_cmd::Show::Schema(kind),
                (Some(path), None) => scene_cmd::Show::Scene { path, comments },
                (None, None) => scene_cmd::Show::Defaults,
            };
            scene_cmd::run(show, &o)
        }),
        Command::Sweep {
            sweep,
            out,
            jobs,
            shard,
            json,
            lab,
        } => lab
            .overrides()
            .and_then(|o| sweep_cmd::run(&sweep, &out, jobs, shard, json, &o)),
        Command::SweepMerge { dirs, out } => sweep_cmd::merge(&dirs, &out),
        Command::Faults {
            dir,
            out,
            jobs,
            lab,
        } => lab
            .overrides()
            .and_then(|o| faults_cmd::run(&dir, out.as_deref(), jobs, &o)),
        Command::Plot {
            csv,
            out,
            x,
            y,
            metric,
            per_seed,
            entity,
        } => plot_cmd::run(&plot_cmd::PlotArgs {
            csv,
            out,
            x,
            y,
            metric,
            per_seed,
            entity,
        }),
        Command::Calibrate {
            calibration,
            out,
            jobs,
            seed,
            at,
            suggest,
            fresh,
            no_prune,
            json,
            lab,
        } => lab.overrides().and_then(|o| {
            let options = calibrate_cmd::Options {
                out: &out,
                jobs,
                seed,
                at: at.as_deref(),
                json,
                suggest,
                fresh,
                prune: !no_prune,
            };
            calibrate_cmd::run(&calibration, options, &o)
        }),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("ballplate: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}
