//! Helpers shared by the tests: the binary, a scratch copy of `studies/`, the shipped files, a
//! study from text, CSV tables read with the `csv` crate, and the study fragments many tests
//! start from.

// Each test crate uses only some of these.
#![allow(dead_code)]

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use speedbump::study::{Source, Study, resolve_study};

/// The `speedbump` binary built for the tests.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_speedbump"))
}

/// Runs the binary with `args` in `dir` and waits for it.
pub fn run_in<I, S>(dir: &Path, args: I) -> Output
where
    I: IntoIterator<Item = S>,
    S: AsRef<OsStr>,
{
    bin().current_dir(dir).args(args).output().unwrap()
}

/// The crate's root folder.
pub fn manifest() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The shipped `studies/` folder.
pub fn studies_dir() -> PathBuf {
    manifest().join("studies")
}

/// The shipped vehicle preset, the paper's SX3255DR434C.
pub fn preset_file() -> PathBuf {
    studies_dir().join("vehicles").join("sx3255dr434c.toml")
}

/// The text of a shipped file under `studies/`.
pub fn shipped(name: &str) -> String {
    std::fs::read_to_string(studies_dir().join(name)).unwrap()
}

/// A study resolved from `text`, its relative paths starting in `studies/`.
pub fn study(text: &str) -> Study {
    let src = Source::from_text("test.toml", text);
    resolve_study(&src, &studies_dir(), false).unwrap_or_else(|e| panic!("{e}"))
}

/// The start of a study of the shipped preset (name and vehicle).
pub const HEAD: &str = r#"
name = "t"
vehicles = ["vehicles/sx3255dr434c.toml"]
"#;

/// The preset laden with its rated payload over type B (JT/T 713-2008: 50 × 380 mm), the seed
/// study's heavier case.
pub const LADEN_TYPE_B: &str = r#"
[[load]]
name = "laden"
payload_fraction = 1.0
[[bump]]
name = "b"
kind = "arc"
height = 0.05
width = 0.38
"#;

/// A study file of crossings of the shipped preset, empty and laden, at `speeds` speeds from
/// 1.8 to 7.0 km/h over type B under the paper's model (point contact, linear tyres), with
/// `extra` appended: `2 · speeds` cases that run fast.
pub fn crossings_file(dir: &Path, name: &str, speeds: usize, extra: &str) -> PathBuf {
    let text = format!(
        r#"
name = "{name}"
vehicles = ["{}"]
speeds_kmh = {{ from = 1.8, to = 7.0, n = {speeds} }}
[[load]]
name = "empty"
payload = 0.0
{LADEN_TYPE_B}contact = "point"
[settings]
tyre = "linear"
{extra}"#,
        preset_file().display()
    );
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(&file, text).unwrap();
    file
}

/// A temporary copy of `studies/`, so that results land in the temporary folder.
pub fn workdir() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    copy_dir(&studies_dir(), &dir.path().join("studies"));
    dir
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let target = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &target);
        } else {
            std::fs::copy(e.path(), target).unwrap();
        }
    }
}

/// A CSV table read with the `csv` crate: its header and its rows, as text (quoted fields
/// unquoted).
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    parse_csv(&text)
}

/// [`read_csv`] of a text.
pub fn parse_csv(text: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut reader = csv::Reader::from_reader(text.trim_start_matches('\u{feff}').as_bytes());
    let header = reader
        .headers()
        .unwrap()
        .iter()
        .map(str::to_owned)
        .collect();
    let rows = reader
        .records()
        .map(|r| r.unwrap().iter().map(str::to_owned).collect())
        .collect();
    (header, rows)
}

/// The cell of `row` in column `name`.
pub fn col<'a>(header: &[String], row: &'a [String], name: &str) -> &'a str {
    let i = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    &row[i]
}

/// The engine's default settings under the linear (bilateral) tyre law: the model the tests
/// of the first-order hold, the fast path's shortcuts and the paper's assumptions are about.
pub fn linear() -> speedbump::sim::Settings {
    speedbump::sim::Settings {
        tyre: speedbump::sim::TyreLaw::Linear,
        ..speedbump::sim::Settings::default()
    }
}

/// A shipped study, `studies/<name>.toml`.
pub fn study_file(name: &str) -> Study {
    speedbump::study::load_study(&studies_dir().join(format!("{name}.toml")))
        .unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// What the study's runner simulates for `case` (`run::case_setup`): the plant of its vehicle
/// (with its model's tyres) in its load state, the paths of its bump on that vehicle under its
/// model's contact, and its settings under its model's tyre law.
pub fn case_setup(
    study: &Study,
    case: &speedbump::study::Case,
) -> (
    speedbump::sim::Plant,
    Vec<speedbump::road::RoadPath>,
    speedbump::sim::Settings,
) {
    let setup = speedbump::run::case_setup(study, case).unwrap();
    (setup.plant, setup.paths, setup.settings)
}

/// The largest body acceleration of an exported case (`speedbump export`'s `y`, whose first
/// column is the body's), m/s².
pub fn exported_body_peak(e: &serde_json::Value) -> f64 {
    e["y"]
        .as_array()
        .unwrap()
        .iter()
        .map(|row| row[0].as_f64().unwrap().abs())
        .fold(0.0, f64::max)
}
