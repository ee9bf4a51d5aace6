//! `mrdamper`: the Rust reference of the MR damper FMU. Runs the paper's experiments, an input
//! file or an identification from measured data, and writes CSV with the interface names.

use mrdamper::io::{output_header, read_table, write_row, Column};
use mrdamper::model::scenario::{self, Row};
use mrdamper::model::{Config, ForceSource, IdentifierModel, Inputs, Method, Preset, Simulation};
use std::fs::File;
use std::io::{self, BufWriter, IsTerminal, Write};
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
  --step SECONDS           communication step of the scenarios (default 0.001)
  --source plant|measured  force the identifier fits with --inputs (default plant;
                           measured needs an F_measured column)
";

const IDENTIFY_USAGE: &str = "\
mrdamper identify: identifies the damper model from measured data (the identifier fits the
column F) and prints the final estimate and the force NRMSE over the last 30 s

USAGE:
  mrdamper identify --data FILE.csv [OPTIONS]        columns time,x,xdot,v,F

  --data FILE.csv          comma-separated, a header naming the columns; times increasing;
                           a non-finite F is a dropout (the sample is skipped)
";

const COMMON_OPTIONS: &str = "\
OPTIONS:
  --preset NAME            plant parameter set: alvarez2002 (default) or spencer1997
  --param NAME=VALUE       override one plant parameter (c0a, c0b, k0, c1a, c1b, k1, x0,
                           alpha_a, alpha_b, gamma, beta, A, n, eta; SI units); repeatable
  --out FILE.csv           write the run here (default: no CSV, summary only; - = stdout)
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
    let mut step = 1e-3;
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
            Long("step") => step = number(&mut parser, "step")?,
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
    if !(step.is_finite() && step > 0.0) {
        return Err(format!("--step {step}: must be > 0"));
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
    config.validate().map_err(|e| e.to_string())?;
    Ok(Options {
        mode,
        config,
        step,
        out,
        quiet,
    })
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

fn open_out(path: &Option<String>) -> Result<Option<Box<dyn Write>>, CliError> {
    let Some(path) = path else { return Ok(None) };
    let mut w: Box<dyn Write> = if path == "-" {
        Box::new(BufWriter::new(io::stdout().lock()))
    } else {
        Box::new(BufWriter::new(
            File::create(path).map_err(|e| format!("cannot create {path}: {e}"))?,
        ))
    };
    writeln!(w, "{}", output_header()).map_err(|e| write_error("the CSV", e))?;
    Ok(Some(w))
}

/// Runs `sim` over `times` with `inputs_at`, writing rows and showing progress.
fn drive(
    sim: &mut Simulation,
    times: &[f64],
    inputs_at: impl FnMut(usize, f64) -> Inputs,
    out: &mut Option<Box<dyn Write>>,
    progress: &mut Progress,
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
            if let Err(e) = write_row(w, row) {
                io_error = Some(e);
            }
        }
        count += 1;
        progress.update(count, total);
        last = Some(*row);
    })
    .map_err(|e| format!("simulation failed at t = {}: {e}", sim.time()))?;
    if let Some(e) = io_error {
        return Err(write_error("the CSV", e));
    }
    Ok(last.expect("a time grid has at least one point"))
}

/// The summary of a run, to `w` (stdout, or stderr when the CSV goes to stdout).
fn print_summary(
    w: &mut dyn Write,
    label: &str,
    row: &Row,
    nrmse: &[(String, f64)],
    sim: &Simulation,
) -> io::Result<()> {
    let o = &row.outputs;
    writeln!(w, "{label}: t = {} s", row.time)?;
    if sim.bank().is_none() && sim.bw().is_none() {
        writeln!(
            w,
            "  theta_hat = [{:.6e}, {:.6e}, {:.6e}, {:.6e}]",
            o.theta[0], o.theta[1], o.theta[2], o.theta[3]
        )?;
        writeln!(
            w,
            "  sigma0 = {:.6e} N/(m V), sigma1 = {:.6e} N s/m, a0 = {:.6e} V/N, a1 = {:.6e} 1/V",
            o.sigma0, o.sigma1, o.a0, o.a1
        )?;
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
        writeln!(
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
        )?;
    }
    for (what, value) in nrmse {
        writeln!(w, "  force NRMSE {what}: {:.3} %", 100.0 * value)?;
    }
    let stats = sim.integrator_stats();
    let samples = sim.sample_counts().0.max(1) as f64;
    writeln!(
            w,
        "  plant integrator ({}): {:.2} RHS and {:.2} Jacobian evaluations per sample, {} rejected steps",
        sim.config().method.name(),
        stats.rhs_evaluations as f64 / samples,
        stats.jacobian_evaluations as f64 / samples,
        stats.rejected_steps
    )?;
    Ok(())
}

fn window_label(sim: &Simulation) -> Vec<(String, f64)> {
    sim.error_window()
        .map(|w| vec![(format!("over {}-{} s", w.from, w.to), w.nrmse())])
        .unwrap_or_default()
}

fn run(options: Options) -> Result<(), CliError> {
    let mut out = open_out(&options.out)?;
    // the summary goes where the CSV does not
    let mut summary: Box<dyn Write> = if options.out.as_deref() == Some("-") {
        Box::new(io::stderr())
    } else {
        Box::new(io::stdout())
    };
    let summary_error = |e| write_error("the summary", e);
    let config = options.config;
    let quiet = options.quiet;
    match &options.mode {
        Mode::Scenario(name) if name == "paper-exp1" => {
            let times = scenario::time_grid(scenario::paper_exp1::DURATION, options.step);
            let mut sim = Simulation::new(config, 0.0, scenario::paper_exp1::inputs(0.0))
                .map_err(|e| e.to_string())?;
            let (from, to) = scenario::paper_exp1::NRMSE_WINDOW;
            sim.track_error(from, to);
            let mut progress = Progress::new(quiet, "paper-exp1");
            let last = drive(
                &mut sim,
                &times,
                |_, t| scenario::paper_exp1::inputs(t),
                &mut out,
                &mut progress,
            )?;
            if !quiet {
                print_summary(
                    &mut *summary,
                    "paper-exp1",
                    &last,
                    &window_label(&sim),
                    &sim,
                )
                .map_err(summary_error)?;
            }
        }
        Mode::Scenario(name) if name == "paper-exp2" => {
            // θ̂ frozen at the end of experiment 1 (docs/model.md §5).
            let (_, exp1) =
                scenario::run_paper_exp1(config, options.step).map_err(|e| e.to_string())?;
            let config2 = scenario::frozen_config(config, &exp1.outputs());
            let times = scenario::time_grid(scenario::paper_exp2::DURATION, options.step);
            let mut sim = Simulation::new(config2, 0.0, scenario::paper_exp2::inputs(0.0))
                .map_err(|e| e.to_string())?;
            let mut rows = Vec::with_capacity(times.len());
            let mut progress = Progress::new(quiet, "paper-exp2");
            let mut total = 0;
            scenario::run(
                &mut sim,
                &times,
                |_, t| scenario::paper_exp2::inputs(t),
                |r| {
                    rows.push(*r);
                    total += 1;
                    progress.update(total, times.len());
                },
            )
            .map_err(|e| e.to_string())?;
            if let Some(w) = out.as_mut() {
                for r in &rows {
                    write_row(w, r).map_err(|e| write_error("the CSV", e))?;
                }
            }
            if !quiet {
                let nrmse = scenario::paper_exp2_nrmse(&rows, config.identifier.sample_period);
                let labelled: Vec<(String, f64)> = scenario::paper_exp2::VOLTAGES
                    .iter()
                    .zip(nrmse)
                    .map(|(v, e)| (format!("at {v} V"), e))
                    .collect();
                print_summary(
                    &mut *summary,
                    "paper-exp2",
                    rows.last().unwrap(),
                    &labelled,
                    &sim,
                )
                .map_err(summary_error)?;
            }
        }
        Mode::Scenario(name) if name == "broadband" => {
            let times = scenario::time_grid(scenario::broadband::DURATION, options.step);
            let mut sim = Simulation::new(config, 0.0, scenario::broadband::inputs(0.0))
                .map_err(|e| e.to_string())?;
            let (from, to) = scenario::broadband::NRMSE_WINDOW;
            sim.track_error(from, to);
            let mut progress = Progress::new(quiet, "broadband");
            let last = drive(
                &mut sim,
                &times,
                |_, t| scenario::broadband::inputs(t),
                &mut out,
                &mut progress,
            )?;
            if !quiet {
                print_summary(&mut *summary, "broadband", &last, &window_label(&sim), &sim)
                    .map_err(summary_error)?;
            }
        }
        Mode::Scenario(other) => {
            return Err(
                format!("unknown scenario `{other}` (paper-exp1, paper-exp2, broadband)").into(),
            )
        }
        Mode::Inputs(path) | Mode::Identify(path) => {
            let identify = matches!(options.mode, Mode::Identify(_));
            let text =
                std::fs::read_to_string(path).map_err(|e| format!("cannot read {path}: {e}"))?;
            let col = |name, required, allow_non_finite| Column {
                name,
                required,
                allow_non_finite,
            };
            let force_name = if identify { "F" } else { "F_measured" };
            let measured = config.identifier.source == ForceSource::Measured;
            let table = read_table(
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
            let mut sim = Simulation::new(config, time[0], inputs_at(0, time[0]))
                .map_err(|e| e.to_string())?;
            let t_end = *time.last().unwrap();
            sim.track_error((t_end - 30.0).max(time[0]), t_end);
            let mut progress = Progress::new(quiet, if identify { "identify" } else { "simulate" });
            let last = drive(&mut sim, time, inputs_at, &mut out, &mut progress)?;
            if !quiet {
                print_summary(&mut *summary, path, &last, &window_label(&sim), &sim)
                    .map_err(summary_error)?;
                let skipped = sim.sample_counts().1;
                if skipped > 0 {
                    writeln!(
                        summary,
                        "  {skipped} samples skipped (non-finite force, or an RLS update \
                         beyond floating point)"
                    )
                    .map_err(summary_error)?;
                }
            }
        }
    }
    if let Some(mut w) = out {
        w.flush().map_err(|e| write_error("the CSV", e))?;
    }
    summary.flush().map_err(summary_error)?;
    Ok(())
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
