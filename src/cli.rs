//! The command line: `speedbump study FILE`, `speedbump modes FILE`.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::{Parser, Subcommand};

use crate::model::{Vehicle, static_loads};
use crate::report::{summary, table};
use crate::sim::Plant;
use crate::study::{self, CaseOutcome, Par, StudyError};

/// Where to put a speed bump in front of a truck scale: simulates a truck crossing the bump,
/// measures how long its vibration takes to die down, and turns that into the minimum
/// bump-to-scale distance.
#[derive(Debug, Parser)]
#[command(name = "speedbump", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a study file: print the tables and write results/<study name>/summary.csv.
    Study {
        /// The study file (TOML), e.g. studies/paper.toml.
        file: PathBuf,
        /// Results folder [default: results/<study name>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads; 0 uses every core.
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Print only where the results went and the short summary.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Print natural frequencies, damping ratios and static axle loads of each load state.
    ///
    /// FILE is a vehicle file (load states: curb and rated payload) or a study file (its
    /// vehicles and load states).
    Modes {
        /// A vehicle file (studies/vehicles/*.toml) or a study file.
        file: PathBuf,
        /// Time step used to build the model, s (only the discretisation depends on it).
        #[arg(long, default_value_t = 1e-3)]
        dt: f64,
    },
}

/// How a run ended, mapped to the exit code by the binary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Every case is valid.
    Ok,
    /// Some cases failed (jump, lift-off, not settled, invalid); their rows say why.
    SomeCasesFailed,
}

/// Whether an error is the user's input (exit code 2) rather than the machine's.
pub fn is_input_error(e: &anyhow::Error) -> bool {
    e.chain().any(|c| c.downcast_ref::<StudyError>().is_some())
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<Outcome> {
    match cli.command {
        Command::Study {
            file,
            out,
            threads,
            quiet,
        } => run_study(&file, out, threads, quiet),
        Command::Modes { file, dt } => run_modes(&file, dt),
    }
}

fn run_study(
    file: &Path,
    out: Option<PathBuf>,
    threads: usize,
    quiet: bool,
) -> anyhow::Result<Outcome> {
    let study = study::load_study(file)?;
    let rows = study::run_study(&study, Par::Threads(threads));
    let mut df = summary::summary_frame(&study, &rows).context("building the summary table")?;
    let out_dir = out.unwrap_or_else(|| Path::new("results").join(&study.name));
    let csv_path = out_dir.join("summary.csv");
    let csv = summary::to_csv(&mut df).context("formatting summary.csv")?;
    summary::write_atomic(&csv_path, &csv)
        .with_context(|| format!("writing {}", csv_path.display()))?;
    if !quiet {
        print!("{}", table::render(&study, &rows));
        println!();
    }
    println!("wrote {}", csv_path.display());
    let failed = rows.iter().filter(|r| r.outcome != CaseOutcome::Ok).count();
    let distances: Vec<(f64, usize)> = rows
        .iter()
        .filter_map(|r| {
            let d = r.result.as_ref()?.required_distance.clone().ok()?;
            Some((d, r.case.index))
        })
        .collect();
    if let (Some(min), Some(max)) = (
        distances.iter().min_by(|a, b| a.0.total_cmp(&b.0)),
        distances.iter().max_by(|a, b| a.0.total_cmp(&b.0)),
    ) {
        let worst = &rows[max.1];
        println!(
            "{} cases, {failed} failed; required distance {:.2} to {:.2} m; worst: case {} ({}, {}, bump `{}`, {} km/h)",
            rows.len(),
            min.0,
            max.0,
            max.1,
            study.vehicles[worst.case.vehicle].name,
            study.loads[worst.case.load].name,
            study.bumps[worst.case.bump].name,
            worst.case.speed_kmh,
        );
    } else {
        println!(
            "{} cases, {failed} failed; no case gave a distance",
            rows.len()
        );
    }
    Ok(if failed == 0 {
        Outcome::Ok
    } else {
        Outcome::SomeCasesFailed
    })
}

fn run_modes(file: &Path, dt: f64) -> anyhow::Result<Outcome> {
    let src = study::Source::read(file).map_err(StudyError::from)?;
    let is_study = src
        .text
        .lines()
        .any(|l| l.trim_start().starts_with("vehicles"));
    let states: Vec<(Vehicle, String)> = if is_study {
        let s = study::load_study(file)?;
        s.vehicles
            .iter()
            .flat_map(|v| {
                s.loads.iter().map(|l| {
                    let kg = l.payload.kg(v);
                    (v.with_payload(kg), l.name.clone())
                })
            })
            .collect()
    } else {
        let v = study::vehicle_file::vehicle_from_source(&src).map_err(StudyError::from)?;
        let rated = v.payload_bay.rated;
        vec![
            (v.clone(), "curb".into()),
            (v.with_payload(rated), "rated payload".into()),
        ]
    };
    for (v, load) in states {
        print!("{}", describe_modes(&v, &load, dt)?);
    }
    Ok(Outcome::Ok)
}

/// Text block: static axle loads and modes of one vehicle in one load state.
pub fn describe_modes(v: &Vehicle, load: &str, dt: f64) -> anyhow::Result<String> {
    use std::fmt::Write;
    let plant = Plant::new(v.clone(), dt).context("building the model")?;
    let w = static_loads(v);
    let mut s = String::new();
    writeln!(
        s,
        "\n{} · {load}: payload {:.0} kg, total {:.0} kg, CoG {:.3} m behind the front axle, {:.2} m high",
        v.name,
        v.payload,
        v.total_mass(),
        (v.body.mass * v.body.cog_x + v.axles.iter().map(|a| a.mass * a.x).sum::<f64>())
            / v.total_mass(),
        v.cog_height()
    )?;
    writeln!(s, "  static axle loads:")?;
    for (a, f) in v.axles.iter().zip(&w.tyre_force) {
        writeln!(
            s,
            "    {:<10} x = {:>5.2} m  {:>9.1} kg  {:>7.2} kN",
            a.name,
            a.x,
            f / crate::G,
            f / 1e3
        )?;
    }
    writeln!(s, "    {:<10} {:>22.1} kg", "total", w.total() / crate::G)?;
    let mut dofs = vec!["z_b".to_string(), "theta".to_string()];
    dofs.extend(v.axles.iter().map(|a| format!("z_{}", a.name)));
    writeln!(s, "  modes:")?;
    writeln!(
        s,
        "    {:>8} {:>9} {:>9}  {:<14} shape [{}]",
        "f_n Hz",
        "ζ",
        "f_d Hz",
        "dominant",
        dofs.join(", ")
    )?;
    for m in &plant.modes {
        // ζ of an undamped mode comes back as ±1e-16; print it as the 0 it is.
        let zeta = if m.damping_ratio.abs() < 1e-9 {
            0.0
        } else {
            m.damping_ratio
        };
        let shape: Vec<String> = m.shape.iter().map(|x| format!("{x:+.3}")).collect();
        let note = if zeta == 0.0 {
            "  undamped"
        } else if m.damping_ratio >= 1.0 {
            "  overdamped"
        } else {
            ""
        };
        writeln!(
            s,
            "    {:>8.3} {:>9.4} {:>9.3}  {:<14} [{}]{note}",
            m.frequency_hz,
            zeta,
            m.damped_frequency_hz,
            dofs[m.dominant_dof()],
            shape.join(", ")
        )?;
    }
    Ok(s)
}
