//! Argument parsing and dispatch of the subcommands.

mod anytime;
mod bn;
mod dataset;
mod experiment;
mod field;
mod lab_experiment;
mod mission;
mod perceive;
mod ros2;
mod sim;
mod train;
mod values;

use clap::{Parser, Subcommand};

/// A failed command: the error to print and the exit code.
pub struct Failure {
    /// 2 for bad input, 1 for a failure while running.
    pub code: u8,
    /// What went wrong, with context.
    pub error: anyhow::Error,
}

/// Marks errors as caused by the user's input (exit code 2).
pub trait InputError<T> {
    /// Converts the error into an input failure.
    fn input(self) -> Result<T, Failure>;
}

impl<T, E: Into<anyhow::Error>> InputError<T> for Result<T, E> {
    fn input(self) -> Result<T, Failure> {
        self.map_err(|e| Failure {
            code: 2,
            error: e.into(),
        })
    }
}

/// Marks errors as failures while running (exit code 1).
pub trait RuntimeError<T> {
    /// Converts the error into a runtime failure.
    fn runtime(self) -> Result<T, Failure>;
}

impl<T, E: Into<anyhow::Error>> RuntimeError<T> for Result<T, E> {
    fn runtime(self) -> Result<T, Failure> {
        self.map_err(|e| Failure {
            code: 1,
            error: e.into(),
        })
    }
}

/// Continuum: multi-modal active perception for science rovers.
#[derive(Debug, Parser)]
#[command(name = "continuum", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Bayesian-network knowledge: validate networks and query posteriors.
    #[command(subcommand)]
    Bn(bn::BnCommand),
    /// The paper's studies: run them and write tables, CSV and plots.
    #[command(subcommand)]
    Experiment(experiment::ExperimentCommand),
    /// The simulated Mars Lab: look at the world and the arm camera.
    #[command(subcommand)]
    Sim(sim::SimCommand),
    /// One closed-loop mission of the simulated rover in the Mars Lab: plan, drive, look, learn.
    Mission(mission::MissionArgs),
    /// Recorded runs (MCAP): what they hold, their frames and poses, offline evaluation.
    #[command(subcommand)]
    Dataset(dataset::DatasetCommand),
    /// The mission executive against a rover over ROS 2 (the physical rover, or `sim-bridge`).
    Rover(ros2::RoverArgs),
    /// The simulated Mars Lab served over ROS 2, for hardware-in-the-loop runs of `rover`.
    #[command(name = "sim-bridge")]
    SimBridge(ros2::BridgeArgs),
    /// Arm-camera perception on image files: rocks and their features, UV level, evaluation.
    Perceive(perceive::PerceiveArgs),
}

/// Runs the parsed command.
pub fn run(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        Command::Bn(cmd) => bn::run(cmd),
        Command::Experiment(cmd) => experiment::run(cmd),
        Command::Sim(cmd) => sim::run(cmd),
        Command::Mission(args) => mission::mission(&args),
        Command::Perceive(args) => perceive::run(args),
        Command::Dataset(cmd) => dataset::run(cmd),
        Command::Rover(args) => ros2::rover(&args),
        Command::SimBridge(args) => ros2::sim_bridge(&args),
    }
}

/// Reads a settings file over the defaults of `C` (`autonomy::settings`): a key left out keeps
/// its default value, even inside a table the file gives; errors name the file, the key and the
/// line.
fn read_settings<C>(path: &std::path::Path) -> anyhow::Result<C>
where
    C: serde::Serialize + serde::de::DeserializeOwned + Default,
{
    use anyhow::Context as _;
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading configuration {}", path.display()))?;
    parse_settings(&text, path)
}

/// As [`read_settings`], of the text of the file at `path`.
fn parse_settings<C>(text: &str, path: &std::path::Path) -> anyhow::Result<C>
where
    C: serde::Serialize + serde::de::DeserializeOwned + Default,
{
    use anyhow::Context as _;
    autonomy::settings::from_toml_over_defaults(text)
        .with_context(|| format!("configuration {}", path.display()))
}

/// Writes `out/config.toml`: every setting the run used, defaults included, so that
/// `--config out/config.toml` (with the same seed and options) runs it again.
fn write_settings<C: serde::Serialize>(out: &std::path::Path, settings: &C) -> anyhow::Result<()> {
    use anyhow::Context as _;
    let path = out.join("config.toml");
    let text = toml::to_string(settings).context("writing the settings as TOML")?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    std::fs::write(
        &path,
        format!(
            "# Every setting of this run, defaults included: pass it back with --config.\n{text}"
        ),
    )
    .with_context(|| format!("writing {}", path.display()))
}
