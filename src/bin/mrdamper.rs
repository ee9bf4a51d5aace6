//! `mrdamper`: the Rust reference of the MR damper FMU. Runs the paper's experiments, an input
//! file or an identification from measured data, and writes CSV with the interface names.

use mrdamper::io::{output_header, read_table, write_row, Column};
use mrdamper::model::scenario::{self, broadband, paper_exp1, paper_exp2, Row};
use mrdamper::model::simulation::{ErrorWindow, INPUT_LIMIT, MAX_SAMPLES_PER_STEP};
use mrdamper::model::{
    Config, ForceSource, IdentifierModel, Inputs, Method, ParameterError, Preset, Simulation,
    SimulationError,
};
use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, IsTerminal, Write};
use std::path::PathBuf;
use std::process::ExitCode;

const USAGE: &str = "\
mrdamper: MR damper (Spencer Bouc-Wen) with online identification (Alvarez & Jimenez 2002, and
an observer bank), the Rust reference of MRDamper.fmu

USAGE:
  mrdamper simulate --scenario paper-exp1|paper-exp2|broadband [OPTIONS]
  mrdamper simulate --inputs FILE.csv [OPTIONS]      columns time,x,xdot,v[,F_measured]
  mrdamper identify --data FILE.csv [OPTIONS]        columns time,x,xdot,v,F
  mrdamper presets                                   the plant parameter sets as JSON (SI)

  mrdamper COMMAND --help                            the options of one command
";

const SIMULATE_USAGE: &str = "\
mrdamper simulate: runs the damper and its identifier over a scenario or an input file and
prints the final estimate and the force NRMSE (a CSV of every communication point with --out)

USAGE:
  mrdamper simulate --scenario paper-exp1|paper-exp2|broadband [OPTIONS]
  mrdamper simulate --inputs FILE.csv [OPTIONS]      columns time,x,xdot,v[,F_measured]

  --scenario NAME          paper-exp1 (identification, 36 s), paper-exp2 (validation, the
                           estimate of paper-exp1 frozen, 12 s), broadband (five sines and
                           voltage steps, 20 s): docs/model.md §5
  --inputs FILE.csv        comma-separated, a header naming the columns; times increasing
  --step SECONDS           communication step of the scenarios (default 0.001; at most the
                           scenario's duration, at least 1e-7 of it: 1e7 steps per run)
  --source plant|measured  force the identifier fits with --inputs (default plant;
                           measured needs an F_measured column)
";

const IDENTIFY_USAGE: &str = "\
mrdamper identify: identifies the damper model from measured data (the identifier fits the
column F) and prints the final estimate and the force NRMSE over the last 30 s

USAGE:
  mrdamper identify --data FILE.csv [OPTIONS]        columns time,x,xdot,v,F

  --data FILE.csv          comma-separated, a header naming the columns; times increasing;
                           a non-finite F (NaN, inf) is a dropout (the sample is skipped)
";

const COMMON_OPTIONS: &str = "\
OPTIONS:
  --preset NAME            plant parameter set: alvarez2002 (default) or spencer1997
  --param NAME=VALUE       override one plant parameter (c0a, c0b, k0, c1a, c1b, k1, x0,
                           alpha_a, alpha_b, gamma, beta, A, n, eta; SI units); repeatable
  --out FILE.csv           write the run here (default: no CSV, summary only; - = stdout);
                           a file is replaced only by a run that succeeds
  --tolerance RTOL         plant integrator relative tolerance (default 1e-6)
  --method NAME            plant integrator: rosenbrock4 (default) or dopri5
  --identifier paper|bank|bw
                           identified model: the paper's LuGre identifier (default), the
                           observer bank (four fixed-rate observers, 20-term regressor) or
                           the Bouc-Wen bank (six models of six Bouc-Wen observers with
                           online model selection, docs/model.md §8)
  --lambda L               forgetting factor, 0 < L <= 1 (default 0.999; every identifier)
  --sample-period TS       identifier sample period in s (default 0.001; every identifier)
  --excitation-min E       dead zone: skip RLS updates whose excitation is below E
                           (default 1, 0 = off; every identifier, docs/model.md §3, §7, §8)
  --freeze                 identification off (the estimate held at its start values)
  --sigma2 S               paper identifier: the known sigma2 in N*s/m (default 2060)
  --theta-start A,B,C,D    paper identifier: initial estimate (default 0,0,0,0)
  --p0 A,B,C,D             paper identifier: initial covariance diagonal
                           (default 1e10,1e14,1e14,1e10)
  --sigma1-min S           paper identifier: lower bound of the sigma1_hat the observer uses,
                           N*s/m (default 100; the reported sigma1 is not clamped)
  --kappa-min K            paper identifier: lower bound of the observer rate in 1/m
                           (default 4000)
  --trace-max T            paper identifier: bound on the normalized covariance trace
                           (default 1e4)
  --bank-rates A,B,C,D     bank: observer rates in 1/m (default 3000,10000,30000,100000)
  --bank-p0 P              bank: initial covariance P0*I on the scaled theta (default 100)
  --bank-trace-max T       bank: bound on the trace of the scaled covariance (default 1e6)
  --bw-rates A,B,C,D,E,F   bw: observer rates in 1/m
                           (default 2000,5000,10000,20000,50000,100000)
  --bw-rhos A,B,C,D,E,F    bw: rho of the six models in m/(N*s) (about 1/c1; default
                           1.5e-5,2e-5,2.5e-5,3e-5,3.5e-5,4e-5)
  --bw-eta E               bw: rate of the identifier's voltage filter in 1/s (default 200)
  --bw-selection-time T    bw: time constant of the model selection in s (default 0.5)
  --bw-p0 P                bw: initial covariance P0*I on the scaled theta (default 100)
  --bw-trace-max T         bw: bound on the trace of each scaled covariance (default 1e6)
  --v-max V                upper end of v_inverse's voltage range (default 2.25; the
                           CSV's F_desired column, if any, is the force it inverts)
  --quiet                  no progress, no summary
  -h, --help               this text
";

const PRESETS_USAGE: &str = "\
mrdamper presets: prints the plant parameter sets (alvarez2002, spencer1997) as JSON, SI units

USAGE:
  mrdamper presets
";

/// The help of `command` (the global one for anything else).
fn help(command: &str) -> String {
    match command {
        "simulate" => format!("{SIMULATE_USAGE}\n{COMMON_OPTIONS}"),
        "identify" => format!("{IDENTIFY_USAGE}\n{COMMON_OPTIONS}"),
        "presets" => PRESETS_USAGE.to_string(),
        _ => USAGE.to_string(),
    }
}

/// The commands, for messages.
const COMMANDS: &str = "simulate, identify, presets";

/// Why the CLI stops early.
#[derive(Debug)]
enum CliError {
    /// Said on stderr, exit status 1.
    Message(String),
    /// The reader of stdout went away (`mrdamper ... --out - | head`): stop quietly, as Unix
    /// tools do.
    BrokenPipe,
}

impl From<String> for CliError {
    fn from(message: String) -> Self {
        CliError::Message(message)
    }
}

/// An error writing `what`; a broken pipe is not one to report.
fn write_error(what: &str, e: io::Error) -> CliError {
    if e.kind() == io::ErrorKind::BrokenPipe {
        CliError::BrokenPipe
    } else {
        CliError::Message(format!("writing {what} failed: {e}"))
    }
}

#[derive(Debug)]
enum Mode {
    Scenario(String),
    Inputs(String),
    Identify(String),
}

struct Options {
    mode: Mode,
    config: Config,
    step: f64,
    out: Option<String>,
    quiet: bool,
}

fn parse_list4(text: &str, what: &str) -> Result<[f64; 4], String> {
    parse_list(text, what)
}

/// A comma-separated list of exactly N numbers.
fn parse_list<const N: usize>(text: &str, what: &str) -> Result<[f64; N], String> {
    let values: Vec<f64> = text
        .split(',')
        .map(|s| s.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("{what}: `{text}` is not a list of {N} numbers"))?;
    values
        .try_into()
        .map_err(|_| format!("{what}: `{text}` must have exactly {N} numbers"))
}

/// The presets by name as JSON, numbers in shortest round-trip form: the one source the Python
/// helpers are checked against.
fn presets_json() -> String {
    let presets: Vec<String> = Preset::ALL
        .iter()
        .map(|preset| {
            let p = preset.parameters();
            let fields: Vec<String> = mrdamper::PlantParameters::NAMES
                .iter()
                .map(|name| format!("\"{name}\": {:?}", p.get(name).expect("a known name")))
                .collect();
            format!("  \"{}\": {{{}}}", preset.name(), fields.join(", "))
        })
        .collect();
    format!("{{\n{}\n}}\n", presets.join(",\n"))
}

fn parse_args() -> Result<Options, String> {
    use lexopt::prelude::*;
    let mut parser = lexopt::Parser::from_env();
    let command = match parser.next().map_err(|e| e.to_string())? {
        Some(Value(v)) => v.string().map_err(|e| e.to_string())?,
        Some(Short('h')) | Some(Long("help")) | None => {
            print!("{USAGE}");
            std::process::exit(0);
        }
        Some(other) => return Err(other.unexpected().to_string()),
    };
    if !["simulate", "identify", "presets"].contains(&command.as_str()) {
        return Err(format!(
            "unknown command `{command}` (commands: {COMMANDS}; `mrdamper --help`)"
        ));
    }
    if command == "presets" {
        match parser.next().map_err(|e| e.to_string())? {
            None => {
                print!("{}", presets_json());
                std::process::exit(0);
            }
            Some(Short('h')) | Some(Long("help")) => {
                print!("{PRESETS_USAGE}");
                std::process::exit(0);
            }
            Some(other) => return Err(format!("presets: {}", other.unexpected())),
        }
    }
    let mut config = Config::default();
    let mut overrides: Vec<(String, f64)> = Vec::new();
    let mut scenario_name = None;
    let mut inputs = None;
    let mut data = None;
    let mut step = None;
    let mut out = None;
    let mut quiet = false;
    let mut source = None;
    let number = |parser: &mut lexopt::Parser, name: &str| -> Result<f64, String> {
        let text = parser
            .value()
            .map_err(|e| e.to_string())?
            .string()
            .map_err(|e| e.to_string())?;
        text.parse::<f64>()
            .map_err(|_| format!("--{name}: `{text}` is not a number"))
    };
    while let Some(arg) = parser.next().map_err(|e| e.to_string())? {
        let text = |parser: &mut lexopt::Parser| -> Result<String, String> {
            parser
                .value()
                .map_err(|e| e.to_string())?
                .string()
                .map_err(|e| e.to_string())
        };
        let id = &mut config.identifier;
        match arg {
            Long("scenario") => scenario_name = Some(text(&mut parser)?),
            Long("inputs") => inputs = Some(text(&mut parser)?),
            Long("data") => data = Some(text(&mut parser)?),
            Long("preset") => {
                let name = text(&mut parser)?;
                config.plant = Preset::from_name(&name)
                    .ok_or_else(|| {
                        format!("unknown preset `{name}` (known: alvarez2002, spencer1997)")
                    })?
                    .parameters();
            }
            Long("param") => {
                let assignment = text(&mut parser)?;
                let (name, value) = assignment
                    .split_once('=')
                    .ok_or_else(|| format!("--param: expected NAME=VALUE, got `{assignment}`"))?;
                let value: f64 = value
                    .parse()
                    .map_err(|_| format!("--param {name}: `{value}` is not a number"))?;
                overrides.push((name.to_string(), value));
            }
            Long("step") => step = Some(number(&mut parser, "step")?),
            Long("out") => out = Some(text(&mut parser)?),
            Long("tolerance") => config.tolerance = number(&mut parser, "tolerance")?,
            Long("method") => {
                let name = text(&mut parser)?;
                config.method = Method::from_name(&name).ok_or_else(|| {
                    format!("unknown method `{name}` (known: rosenbrock4, dopri5)")
                })?;
            }
            Long("lambda") => id.forgetting_factor = number(&mut parser, "lambda")?,
            Long("sample-period") => id.sample_period = number(&mut parser, "sample-period")?,
            Long("sigma2") => id.sigma2 = number(&mut parser, "sigma2")?,
            Long("theta-start") => {
                id.theta_start = parse_list4(&text(&mut parser)?, "--theta-start")?
            }
            Long("p0") => id.p0_diagonal = parse_list4(&text(&mut parser)?, "--p0")?,
            Long("sigma1-min") => id.sigma1_min = number(&mut parser, "sigma1-min")?,
            Long("kappa-min") => id.kappa_min = number(&mut parser, "kappa-min")?,
            Long("trace-max") => id.covariance_trace_max = number(&mut parser, "trace-max")?,
            Long("excitation-min") => id.excitation_min = number(&mut parser, "excitation-min")?,
            Long("freeze") => id.enabled = false,
            Long("identifier") => {
                let name = text(&mut parser)?;
                config.identifier_model = IdentifierModel::from_name(&name)
                    .ok_or_else(|| format!("--identifier: `{name}` is not paper, bank or bw"))?;
            }
            Long("bank-rates") => {
                config.bank.rates = parse_list4(&text(&mut parser)?, "--bank-rates")?
            }
            Long("bank-p0") => config.bank.p0 = number(&mut parser, "bank-p0")?,
            Long("bw-rates") => config.bw.rates = parse_list(&text(&mut parser)?, "--bw-rates")?,
            Long("bw-rhos") => config.bw.rhos = parse_list(&text(&mut parser)?, "--bw-rhos")?,
            Long("bw-eta") => config.bw.eta = number(&mut parser, "bw-eta")?,
            Long("bw-selection-time") => {
                config.bw.selection_time = number(&mut parser, "bw-selection-time")?
            }
            Long("bw-p0") => config.bw.p0 = number(&mut parser, "bw-p0")?,
            Long("bw-trace-max") => {
                config.bw.covariance_trace_max = number(&mut parser, "bw-trace-max")?
            }
            Long("v-max") => config.v_max = number(&mut parser, "v-max")?,
            Long("bank-trace-max") => {
                config.bank.covariance_trace_max = number(&mut parser, "bank-trace-max")?
            }
            Long("source") => {
                source = Some(match text(&mut parser)?.as_str() {
                    "plant" => ForceSource::Plant,
                    "measured" => ForceSource::Measured,
                    other => return Err(format!("--source: `{other}` is not plant or measured")),
                })
            }
            Long("quiet") => quiet = true,
            Short('h') | Long("help") => {
                print!("{}", help(&command));
                std::process::exit(0);
            }
            other => return Err(other.unexpected().to_string()),
        }
    }
    for (name, value) in overrides {
        config
            .plant
            .set(&name, value)
            .ok_or_else(|| format!("--param: unknown plant parameter `{name}`"))?;
    }
    let mode = match (command.as_str(), scenario_name, inputs, data) {
        ("simulate", Some(s), None, None) => Mode::Scenario(s),
        ("simulate", None, Some(f), None) => Mode::Inputs(f),
        ("identify", None, None, Some(f)) => Mode::Identify(f),
        ("simulate", ..) => {
            return Err("simulate needs exactly one of --scenario or --inputs".into())
        }
        ("identify", ..) => return Err("identify needs --data FILE.csv".into()),
        (other, ..) => return Err(format!("unknown command `{other}` (commands: {COMMANDS})")),
    };
    let step = match (&mode, step) {
        (Mode::Scenario(_), Some(step)) if !(step.is_finite() && step > 0.0) => {
            return Err(format!("--step {step:e}: must be finite and > 0"))
        }
        (Mode::Scenario(_), step) => step.unwrap_or(1e-3),
        // ignoring it would let a user believe the file was resampled
        (_, Some(_)) => {
            return Err("--step applies to --scenario only: an input file has its own times".into())
        }
        (_, None) => 1e-3,
    };
    match (&mode, source) {
        (Mode::Identify(_), Some(ForceSource::Plant)) => {
            return Err("identify always fits the measured force F; drop --source".into())
        }
        (Mode::Identify(_), _) => config.identifier.source = ForceSource::Measured,
        (Mode::Scenario(_), Some(ForceSource::Measured)) => {
            return Err("--source measured needs --inputs with an F_measured column".into())
        }
        (_, Some(s)) => config.identifier.source = s,
        _ => {}
    }
    config.validate().map_err(|e| parameter_message(&e))?;
    Ok(Options {
        mode,
        config,
        step,
        out,
        quiet,
    })
}

/// The CLI option that sets the configuration parameter `name` (its interface name), if any.
fn option_of(name: &str) -> Option<&'static str> {
    if mrdamper::PlantParameters::NAMES.contains(&name) {
        return Some("--param or --preset");
    }
    let option = match name {
        "lambda" => "--lambda",
        "sample_period" => "--sample-period",
        "sigma2" => "--sigma2",
        "sigma1_min" => "--sigma1-min",
        "kappa_min" => "--kappa-min",
        "covariance_trace_max" => "--trace-max",
        "excitation_min" => "--excitation-min",
        "bank_P0" => "--bank-p0",
        "bank_covariance_trace_max" => "--bank-trace-max",
        "bw_eta" => "--bw-eta",
        "bw_selection_time" => "--bw-selection-time",
        "bw_P0" => "--bw-p0",
        "bw_covariance_trace_max" => "--bw-trace-max",
        "v_max" => "--v-max",
        "tolerance" => "--tolerance",
        _ if name.starts_with("theta") && name.ends_with("_start") => "--theta-start",
        _ if name.starts_with("P0_") => "--p0",
        _ if name.starts_with("bank_rate_") => "--bank-rates",
        _ if name.starts_with("bw_rate_") => "--bw-rates",
        _ if name.starts_with("bw_rho_") => "--bw-rhos",
        _ => return None,
    };
    Some(option)
}

/// A refused parameter, with the option that set it and the value in exponent form (a value
/// like 1e300 would otherwise print as 301 digits).
fn parameter_message(e: &ParameterError) -> String {
    let option = option_of(e.name)
        .map(|o| format!(" ({o})"))
        .unwrap_or_default();
    let valid = if e.valid.contains("finite") {
        e.valid.to_string()
    } else {
        format!("finite and {}", e.valid)
    };
    format!(
        "invalid parameter {} = {:e}{option}: must be {valid}",
        e.name, e.value
    )
}

/// The simulation's refusal in the CLI's words: numbers in exponent form, the options to change.
fn simulation_message(e: &SimulationError) -> String {
    const RANGE: &str = "where the model's forces would overflow (SI units: m, m/s, V, N)";
    match e {
        SimulationError::Parameter(p) => parameter_message(p),
        SimulationError::NonFiniteInput { name, value } => {
            format!("input {name} = {value:e} is not finite")
        }
        SimulationError::InputOutOfRange { name, value } => {
            format!("input {name} = {value:e} is beyond ±{INPUT_LIMIT:e}, {RANGE}")
        }
        SimulationError::ExtrapolatedOutOfRange { name, value, h } => format!(
            "input {name}, extrapolated over a step of {h:e} s (x by xdot), reaches {value:e}, \
             beyond ±{INPUT_LIMIT:e}, {RANGE}"
        ),
        SimulationError::StepTooLong { h, sample_period } => {
            samples_per_step_message(*h, *sample_period)
        }
        SimulationError::InvalidStepSize(h) => {
            format!("a communication step of {h:e} s: must be finite and > 0")
        }
        other => other.to_string(),
    }
}

fn samples_per_step_message(h: f64, sample_period: f64) -> String {
    format!(
        "a communication step of {h:e} s would take {:.3e} identifier samples of {sample_period:e} \
         s (--sample-period; at most {MAX_SAMPLES_PER_STEP:e} per step)",
        h / sample_period
    )
}

/// Refuses, before anything is written, a step the simulation would refuse at its first step.
fn check_samples_per_step(h: f64, config: &Config) -> Result<(), String> {
    let sample_period = config.identifier.sample_period;
    if h / sample_period > MAX_SAMPLES_PER_STEP {
        return Err(samples_per_step_message(h, sample_period));
    }
    Ok(())
}

/// Most identifier samples of one run: 1e8 are 28 hours of data at the default 1 ms, and minutes
/// of work with the Bouc-Wen bank; a `--sample-period` that asks for more (1e-9 s over experiment
/// 1 is 3.6e10 samples, hours) is a typo rather than a study.
const MAX_SAMPLES_PER_RUN: f64 = 1e8;

/// Refuses, before anything is written, a run of `span` seconds with more than
/// [`MAX_SAMPLES_PER_RUN`] identifier samples.
fn check_samples_per_run(span: f64, config: &Config) -> Result<(), String> {
    let sample_period = config.identifier.sample_period;
    let samples = span / sample_period;
    if samples > MAX_SAMPLES_PER_RUN {
        return Err(format!(
            "--sample-period {sample_period:e} s makes {samples:.3e} identifier samples over \
             {span:e} s (at most {MAX_SAMPLES_PER_RUN:e} per run): use --sample-period {:e} or \
             longer",
            span / MAX_SAMPLES_PER_RUN
        ));
    }
    Ok(())
}

/// Most communication steps of one run: 1e7 rows are already a CSV of some 12 GB and minutes of
/// work, a step that asks for more is a typo rather than a study, and at 1e-9 s the time grid
/// alone would not fit in memory (the FMU draws the same line at 1e7 samples per step).
const MAX_STEPS: f64 = 1e7;

/// The communication points of scenario `name` (`duration` s) at `step`: refused when the run
/// would have no step at all or more than [`MAX_STEPS`].
fn scenario_grid(name: &str, duration: f64, step: f64) -> Result<Vec<f64>, String> {
    if step > duration {
        return Err(format!(
            "--step {step:e} s is longer than {name} ({duration} s): the run would end at t = 0 \
             with nothing simulated"
        ));
    }
    let steps = (duration / step).round();
    if steps > MAX_STEPS {
        return Err(format!(
            "--step {step:e} s makes {steps:.3e} steps over the {duration} s of {name} (at \
             most {MAX_STEPS:e} per run): use --step {:e} or longer",
            duration / MAX_STEPS
        ));
    }
    Ok(scenario::time_grid(duration, step))
}

/// Shows the fraction done on stderr when it is a terminal.
struct Progress {
    enabled: bool,
    last_percent: i64,
    label: &'static str,
}

impl Progress {
    fn new(quiet: bool, label: &'static str) -> Self {
        Progress {
            enabled: !quiet && io::stderr().is_terminal(),
            last_percent: -1,
            label,
        }
    }
    fn update(&mut self, done: usize, total: usize) {
        if !self.enabled {
            return;
        }
        let percent = (100 * done / total.max(1)) as i64;
        if percent != self.last_percent {
            self.last_percent = percent;
            eprint!("\r{}: {percent:3}%", self.label);
            if done + 1 >= total {
                eprintln!();
            }
        }
    }
}

/// A temporary file that is removed unless it was renamed over its target.
struct Temporary {
    path: PathBuf,
    keep: bool,
}

impl Drop for Temporary {
    fn drop(&mut self) {
        if !self.keep {
            let _ = fs::remove_file(&self.path);
        }
    }
}

/// Where `--out` sends the CSV, checked before the run so that a bad target fails at once.
enum Target {
    Stdout,
    /// A regular file (or none yet): written as `<name>.tmp-<pid>` next to it and renamed over
    /// it when the run succeeded, so that a failed run leaves an existing file as it was. The
    /// path is the file itself when `--out` names a symbolic link, which thus stays a link.
    File {
        shown: String,
        path: PathBuf,
    },
    /// A device or a FIFO (`/dev/null`, a named pipe): written in place, since renaming over
    /// it would replace the node instead of writing to it.
    Special {
        shown: String,
    },
}

impl Target {
    fn check(out: &Option<String>) -> Result<Option<Target>, String> {
        let Some(shown) = out else { return Ok(None) };
        if shown == "-" {
            return Ok(Some(Target::Stdout));
        }
        let cannot = |e: io::Error| format!("cannot write {shown}: {e}");
        match fs::metadata(shown) {
            Ok(meta) if meta.is_dir() => Err(format!("cannot write {shown}: it is a directory")),
            Ok(meta) if !meta.is_file() => Ok(Some(Target::Special {
                shown: shown.clone(),
            })),
            Ok(_) => {
                // the permission File::create would have checked: a read-only file stays so
                OpenOptions::new().write(true).open(shown).map_err(cannot)?;
                let path = fs::canonicalize(shown).map_err(cannot)?;
                Ok(Some(Target::File {
                    shown: shown.clone(),
                    path,
                }))
            }
            Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(Some(Target::File {
                shown: shown.clone(),
                path: PathBuf::from(shown),
            })),
            Err(e) => Err(cannot(e)),
        }
    }

    /// Opens the target and writes the header: the first byte any reader sees.
    fn open(self) -> Result<Sink, CliError> {
        let mut sink = match self {
            Target::Stdout => Sink::Stdout(BufWriter::new(io::stdout().lock())),
            Target::Special { shown } => Sink::Special(BufWriter::new(
                OpenOptions::new()
                    .write(true)
                    .open(&shown)
                    .map_err(|e| format!("cannot write {shown}: {e}"))?,
            )),
            Target::File { shown, path } => {
                let mut name = path.file_name().unwrap_or_default().to_os_string();
                name.push(format!(".tmp-{}", std::process::id()));
                let temporary = Temporary {
                    path: path.with_file_name(name),
                    keep: false,
                };
                let file = File::create(&temporary.path).map_err(|e| {
                    format!(
                        "cannot write {shown} (through {}): {e}",
                        temporary.path.display()
                    )
                })?;
                if let Ok(meta) = fs::metadata(&path) {
                    // the replacement keeps the mode of the file it replaces
                    let _ = fs::set_permissions(&temporary.path, meta.permissions());
                }
                Sink::File {
                    writer: BufWriter::new(file),
                    temporary,
                    shown,
                    path,
                }
            }
        };
        writeln!(sink.writer(), "{}", output_header()).map_err(|e| write_error("the CSV", e))?;
        Ok(sink)
    }
}

/// An open `--out`.
enum Sink {
    Stdout(BufWriter<io::StdoutLock<'static>>),
    Special(BufWriter<File>),
    File {
        writer: BufWriter<File>,
        temporary: Temporary,
        shown: String,
        path: PathBuf,
    },
}

impl Sink {
    fn writer(&mut self) -> &mut dyn Write {
        match self {
            Sink::Stdout(w) => w,
            Sink::Special(w) => w,
            Sink::File { writer, .. } => writer,
        }
    }

    /// Completes the CSV: flushed, and a file renamed over its target.
    fn commit(self) -> Result<(), CliError> {
        match self {
            Sink::Stdout(mut w) => w.flush().map_err(|e| write_error("the CSV", e)),
            Sink::Special(mut w) => w.flush().map_err(|e| write_error("the CSV", e)),
            Sink::File {
                writer,
                mut temporary,
                shown,
                path,
            } => {
                let failed = |e: io::Error| CliError::from(format!("writing {shown} failed: {e}"));
                let file = writer.into_inner().map_err(|e| failed(e.into_error()))?;
                // on disk before it replaces the old file, which a crash must not leave empty
                file.sync_all().map_err(failed)?;
                fs::rename(&temporary.path, &path).map_err(failed)?;
                temporary.keep = true;
                Ok(())
            }
        }
    }
}

/// Runs `sim` over `times` with `inputs_at`, writing rows, showing progress and handing every
/// row to `observe`; returns the last row.
fn drive(
    sim: &mut Simulation,
    times: &[f64],
    inputs_at: impl FnMut(usize, f64) -> Inputs,
    out: &mut Option<Sink>,
    progress: &mut Progress,
    mut observe: impl FnMut(&Row),
) -> Result<Row, CliError> {
    let mut last = None;
    let mut io_error = None;
    let total = times.len();
    let mut count = 0;
    let mut negative_voltage_reported = false;
    scenario::run(sim, times, inputs_at, |row| {
        // as the FMU does: a negative voltage acts as 0, said once per run
        if row.inputs.v < 0.0 && !negative_voltage_reported {
            negative_voltage_reported = true;
            eprintln!(
                "mrdamper: warning: negative voltage v = {} V at t = {} s treated as 0 (MR \
                 voltages are non-negative; said once)",
                row.inputs.v, row.time
            );
        }
        if let (Some(w), None) = (out.as_mut(), &io_error) {
            if let Err(e) = write_row(&mut w.writer(), row) {
                io_error = Some(e);
            }
        }
        observe(row);
        count += 1;
        progress.update(count, total);
        last = Some(*row);
    })
    .map_err(|e| {
        format!(
            "simulation failed at t = {:e} s: {}",
            sim.time(),
            simulation_message(&e)
        )
    })?;
    if let Some(e) = io_error {
        return Err(write_error("the CSV", e));
    }
    // every grid and every accepted file has two points or more
    Ok(last.expect("a run has at least one point"))
}

/// An NRMSE for the summary: a percentage, or why there is none. A number for an empty window
/// would read as a perfect fit.
fn nrmse_text(squared_error: f64, squared_target: f64, count: u64) -> String {
    let ratio = (squared_error / squared_target).sqrt();
    if count == 0 {
        "n/a (no identifier sample in this window)".into()
    } else if squared_target == 0.0 {
        "n/a (the target force is 0 throughout)".into()
    } else if !ratio.is_finite() {
        "n/a (the squared errors overflow floating point)".into()
    } else {
        format!("{:.3} %", 100.0 * ratio)
    }
}

fn window_nrmse(sim: &Simulation) -> Vec<(String, String)> {
    sim.error_window()
        .map(|w: &ErrorWindow| {
            vec![(
                format!("over {}-{} s", w.from, w.to),
                nrmse_text(w.sum_squared_error, w.sum_squared_target, w.count),
            )]
        })
        .unwrap_or_default()
}

/// The sums of [`scenario::paper_exp2_nrmse`], gathered row by row so that a run keeps no rows
/// in memory: the row at t carries the sample at t − Ts, the first row none, and the first
/// [`paper_exp2::SETTLE`] s of each voltage are left out.
struct Exp2Error {
    sample_period: f64,
    first: bool,
    squared_error: [f64; 3],
    squared_target: [f64; 3],
    count: [u64; 3],
}

impl Exp2Error {
    fn new(sample_period: f64) -> Self {
        Exp2Error {
            sample_period,
            first: true,
            squared_error: [0.0; 3],
            squared_target: [0.0; 3],
            count: [0; 3],
        }
    }

    fn add(&mut self, r: &Row) {
        if std::mem::take(&mut self.first) {
            return;
        }
        let t_sample = r.time - self.sample_period;
        let s = paper_exp2::segment(t_sample);
        if t_sample - s as f64 * paper_exp2::SEGMENT >= paper_exp2::SETTLE {
            let target = r.outputs.f_hat + r.outputs.f_error;
            self.squared_error[s] += r.outputs.f_error * r.outputs.f_error;
            self.squared_target[s] += target * target;
            self.count[s] += 1;
        }
    }

    fn lines(&self) -> Vec<(String, String)> {
        (0..3)
            .map(|s| {
                (
                    format!("at {} V", paper_exp2::VOLTAGES[s]),
                    nrmse_text(self.squared_error[s], self.squared_target[s], self.count[s]),
                )
            })
            .collect()
    }
}

/// What the summary says besides the estimate.
struct Summary<'a> {
    label: &'a str,
    /// (window, NRMSE text) lines.
    nrmse: Vec<(String, String)>,
    /// Why identification was off and what the estimate is then, when it was off.
    frozen: Option<&'static str>,
    /// Whether the command simulated the plant (not `identify`, whose force is measured).
    plant: bool,
    /// Whether to say how many samples were skipped (input files: dropouts).
    skipped: bool,
}

/// The summary of a run (to stdout, or stderr when the CSV goes to stdout).
fn summary_text(s: &Summary, row: &Row, sim: &Simulation) -> String {
    use std::fmt::Write as _;
    let mut w = String::new();
    let o = &row.outputs;
    let _ = writeln!(w, "{}: t = {} s", s.label, row.time);
    let paper = sim.bank().is_none() && sim.bw().is_none();
    if let Some(what) = s.frozen {
        let _ = writeln!(
            w,
            "  identification off: {what}{}",
            if paper {
                "; sigma0..a1 are Eq. (17) of it (sigma1 = theta4 - sigma2)"
            } else {
                ""
            }
        );
    }
    if paper {
        let recovered = &sim.identifier().recovered;
        // Eq. (17)'s ratios have no value when their denominator vanishes (e.g. at θ̂ = 0):
        // the CSV holds the last valid one, the summary says so instead of printing it
        let a0 = if recovered.a0_valid {
            format!("{:.6e} V/N", o.a0)
        } else {
            "n/a (theta2/(theta1*sigma1) undefined)".into()
        };
        let a1 = if recovered.a1_valid {
            format!("{:.6e} 1/V", o.a1)
        } else {
            "n/a (theta3/theta2 undefined)".into()
        };
        let _ = writeln!(
            w,
            "  theta_hat = [{:.6e}, {:.6e}, {:.6e}, {:.6e}]",
            o.theta[0], o.theta[1], o.theta[2], o.theta[3]
        );
        let _ = writeln!(
            w,
            "  sigma0 = {:.6e} N/(m V), sigma1 = {:.6e} N s/m, a0 = {a0}, a1 = {a1}",
            o.sigma0, o.sigma1
        );
    }
    // The banks' recovered quantities at three voltages (docs/model.md §7-8); the paper's model
    // reports its θ̂ and Eq. (17) above instead.
    let label = match sim.bw() {
        Some(bw) => Some(format!(
            "Bouc-Wen bank, model {} of {} (rho = {:e} m/(N s))",
            bw.reported + 1,
            mrdamper::model::bw::MODELS,
            sim.bw_rho()
        )),
        None => sim.bank().map(|_| "observer bank".to_string()),
    };
    if let Some(label) = label {
        let [r0, r1, r2] = [0.0, 1.0, 2.25].map(|v| sim.sliding_at(v));
        let _ = writeln!(
            w,
            "  {label}: F_y = {:.1} / {:.1} / {:.1} N and c = {:.1} / {:.1} / {:.1} N s/m \
             at 0 / 1 / 2.25 V, k = {:.1} N/m, f0 = {:.2} N",
            r0.yield_force,
            r1.yield_force,
            r2.yield_force,
            r0.post_yield_damping,
            r1.post_yield_damping,
            r2.post_yield_damping,
            r0.stiffness,
            r0.force_offset
        );
    }
    for (what, value) in &s.nrmse {
        let _ = writeln!(w, "  force NRMSE {what}: {value}");
    }
    if s.plant {
        let stats = sim.integrator_stats();
        let samples = sim.sample_counts().0.max(1) as f64;
        let _ = writeln!(
            w,
            "  plant integrator ({}): {:.2} RHS and {:.2} Jacobian evaluations per sample, {} \
             rejected steps",
            sim.config().method.name(),
            stats.rhs_evaluations as f64 / samples,
            stats.jacobian_evaluations as f64 / samples,
            stats.rejected_steps
        );
    }
    let skipped = sim.sample_counts().1;
    if s.skipped && skipped > 0 {
        let _ = writeln!(
            w,
            "  {skipped} samples skipped (non-finite force, or an RLS update beyond floating \
             point)"
        );
    }
    w
}

/// Completes the CSV, then prints the summary (after: a summary that cannot be written must
/// not cost the CSV).
fn finish(
    out: Option<Sink>,
    options: &Options,
    summary: impl FnOnce() -> String,
) -> Result<(), CliError> {
    if let Some(sink) = out {
        sink.commit()?;
    }
    if options.quiet {
        return Ok(());
    }
    let text = summary();
    let result = if options.out.as_deref() == Some("-") {
        io::stderr().write_all(text.as_bytes())
    } else {
        let mut stdout = io::stdout();
        stdout
            .write_all(text.as_bytes())
            .and_then(|()| stdout.flush())
    };
    result.map_err(|e| write_error("the summary", e))
}

fn simulation_error(e: SimulationError) -> CliError {
    simulation_message(&e).into()
}

/// What the estimate is when identification is off, in a run that is not experiment 2.
fn frozen(config: &Config) -> Option<&'static str> {
    (!config.identifier.enabled).then_some("the estimate is the start value (--freeze), not fitted")
}

/// A scenario whose inputs are a function of time, with its NRMSE window.
fn run_scenario(
    options: &Options,
    name: &'static str,
    duration: f64,
    inputs: fn(f64) -> Inputs,
    (from, to): (f64, f64),
) -> Result<(), CliError> {
    let target = Target::check(&options.out)?;
    let times = scenario_grid(name, duration, options.step)?;
    check_samples_per_step(options.step, &options.config)?;
    check_samples_per_run(duration, &options.config)?;
    let mut sim = Simulation::new(options.config, 0.0, inputs(0.0)).map_err(simulation_error)?;
    sim.track_error(from, to);
    let mut out = target.map(Target::open).transpose()?;
    let mut progress = Progress::new(options.quiet, name);
    let last = drive(
        &mut sim,
        &times,
        |_, t| inputs(t),
        &mut out,
        &mut progress,
        |_| {},
    )?;
    let summary = Summary {
        label: name,
        nrmse: window_nrmse(&sim),
        frozen: frozen(&options.config),
        plant: true,
        skipped: false,
    };
    finish(out, options, || summary_text(&summary, &last, &sim))
}

/// Experiment 2: experiment 1 first (not written), then its estimate frozen (docs/model.md §5).
fn run_paper_exp2(options: &Options) -> Result<(), CliError> {
    let target = Target::check(&options.out)?;
    let times2 = scenario_grid("paper-exp2", paper_exp2::DURATION, options.step)?;
    let times1 = scenario_grid(
        "paper-exp1 (which paper-exp2 runs first)",
        paper_exp1::DURATION,
        options.step,
    )?;
    let config = options.config;
    check_samples_per_step(options.step, &config)?;
    check_samples_per_run(paper_exp1::DURATION + paper_exp2::DURATION, &config)?;
    let mut exp1 =
        Simulation::new(config, 0.0, paper_exp1::inputs(0.0)).map_err(simulation_error)?;
    let mut progress = Progress::new(options.quiet, "paper-exp1");
    let mut done = 0;
    scenario::run(
        &mut exp1,
        &times1,
        |_, t| paper_exp1::inputs(t),
        |_| {
            done += 1;
            progress.update(done, times1.len());
        },
    )
    .map_err(|e| {
        format!(
            "paper-exp1 (before paper-exp2) failed at t = {:e} s: {}",
            exp1.time(),
            simulation_message(&e)
        )
    })?;
    let config2 = scenario::frozen_config(config, &exp1.outputs());
    let mut sim =
        Simulation::new(config2, 0.0, paper_exp2::inputs(0.0)).map_err(simulation_error)?;
    let mut out = target.map(Target::open).transpose()?;
    let mut progress = Progress::new(options.quiet, "paper-exp2");
    let mut error = Exp2Error::new(config.identifier.sample_period);
    let last = drive(
        &mut sim,
        &times2,
        |_, t| paper_exp2::inputs(t),
        &mut out,
        &mut progress,
        |r| error.add(r),
    )?;
    let summary = Summary {
        label: "paper-exp2",
        nrmse: error.lines(),
        frozen: Some(if config.identifier.enabled {
            "paper-exp2 holds the estimate paper-exp1 ended with"
        } else {
            "the estimate is the start value (--freeze: paper-exp1 held it too), not fitted"
        }),
        plant: true,
        skipped: false,
    };
    finish(out, options, || summary_text(&summary, &last, &sim))
}

/// `simulate --inputs FILE` and `identify --data FILE`.
fn run_file(options: &Options, path: &str) -> Result<(), CliError> {
    let identify = matches!(options.mode, Mode::Identify(_));
    let config = options.config;
    let target = Target::check(&options.out)?;
    let text = fs::read_to_string(path).map_err(|e| format!("cannot read {path}: {e}"))?;
    let col = |name, required, allow_non_finite| Column {
        name,
        required,
        allow_non_finite,
    };
    let force_name = if identify { "F" } else { "F_measured" };
    let measured = config.identifier.source == ForceSource::Measured;
    let mut table = read_table(
        &text,
        &[
            col("time", true, false),
            col("x", true, false),
            col("xdot", true, false),
            col("v", true, false),
            col(force_name, measured, true),
            col("F_desired", false, false),
        ],
    )
    .map_err(|e| format!("{path}: {e}"))?;
    if let Some(force) = table.columns[4].as_mut() {
        // the help promises that any non-finite force is a dropout; the model takes NaN as one
        // and refuses an infinite force
        for f in force.iter_mut().filter(|f| f.is_infinite()) {
            *f = f64::NAN;
        }
    }
    let c = |k: usize| table.columns[k].as_deref();
    let (time, x, xdot, v) = (c(0).unwrap(), c(1).unwrap(), c(2).unwrap(), c(3).unwrap());
    let (force, desired) = (c(4), c(5));
    let inputs_at = |i: usize, _t: f64| Inputs {
        x: x[i],
        xdot: xdot[i],
        v: v[i],
        f_measured: force.map_or(0.0, |f| f[i]),
        f_desired: desired.map_or(0.0, |f| f[i]),
    };
    let mut sim =
        Simulation::new(config, time[0], inputs_at(0, time[0])).map_err(simulation_error)?;
    // Every row through the model's own input check on a copy, before the first byte of the
    // CSV: a bad value on line 90 000 must not leave a truncated CSV on stdout.
    let mut probe = sim.clone();
    for (i, &t) in time.iter().enumerate() {
        probe.set_inputs(inputs_at(i, t)).map_err(|e| {
            format!(
                "{path}: line {}: {}",
                table.lines[i],
                simulation_message(&e)
            )
        })?;
    }
    let longest = time.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
    check_samples_per_step(longest, &config).map_err(|e| format!("{path}: {e}"))?;
    let t_end = *time.last().unwrap();
    check_samples_per_run(t_end - time[0], &config).map_err(|e| format!("{path}: {e}"))?;
    sim.track_error((t_end - 30.0).max(time[0]), t_end);
    let mut out = target.map(Target::open).transpose()?;
    let mut progress = Progress::new(
        options.quiet,
        if identify { "identify" } else { "simulate" },
    );
    let last = drive(&mut sim, time, inputs_at, &mut out, &mut progress, |_| {})?;
    let (samples, skipped, _) = sim.sample_counts();
    if identify && samples == skipped {
        // nothing was fitted: a summary would present the start values as a result
        return Err(if samples == 0 {
            format!(
                "{path}: its {:e} s hold no identifier sample (--sample-period {:e} s): \
                 nothing identified",
                t_end - time[0],
                config.identifier.sample_period
            )
        } else {
            format!(
                "{path}: all {samples} identifier samples were skipped (non-finite force F, or an \
                 RLS update beyond floating point): nothing identified"
            )
        }
        .into());
    }
    let summary = Summary {
        label: path,
        nrmse: window_nrmse(&sim),
        frozen: frozen(&config),
        plant: !identify,
        skipped: true,
    };
    finish(out, options, || summary_text(&summary, &last, &sim))
}

fn run(options: Options) -> Result<(), CliError> {
    match &options.mode {
        Mode::Scenario(name) => match name.as_str() {
            "paper-exp1" => run_scenario(
                &options,
                "paper-exp1",
                paper_exp1::DURATION,
                paper_exp1::inputs,
                paper_exp1::NRMSE_WINDOW,
            ),
            "paper-exp2" => run_paper_exp2(&options),
            "broadband" => run_scenario(
                &options,
                "broadband",
                broadband::DURATION,
                broadband::inputs,
                broadband::NRMSE_WINDOW,
            ),
            other => Err(
                format!("unknown scenario `{other}` (paper-exp1, paper-exp2, broadband)").into(),
            ),
        },
        Mode::Inputs(path) | Mode::Identify(path) => run_file(&options, path),
    }
}

fn main() -> ExitCode {
    match parse_args().map_err(CliError::from).and_then(run) {
        Ok(()) | Err(CliError::BrokenPipe) => ExitCode::SUCCESS,
        Err(CliError::Message(message)) => {
            eprintln!("mrdamper: {message}");
            ExitCode::FAILURE
        }
    }
}
