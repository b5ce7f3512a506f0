//! The study parser under random input (README "Study files"): random and mutated study files
//! never make it panic, and every rejection names a key and a line.

mod common;
use common::*;

use std::path::Path;

use proptest::prelude::*;
use speedbump::study::{Source, resolve_study};

fn paper() -> String {
    shipped("paper.toml")
}

/// Resolves `text` as a study next to the shipped vehicles; a rejection must name a key.
fn judge(text: &str) -> Result<(), TestCaseError> {
    let src = Source::from_text("mutated.toml", text);
    let dir = studies_dir();
    if let Err(e) = resolve_study(&src, &dir, false) {
        prop_assert!(!e.key.0.is_empty(), "no key in: {e}\n--- text ---\n{text}");
        prop_assert!(
            e.line.is_some() || e.file != Path::new("mutated.toml"),
            "no line in: {e}"
        );
    }
    Ok(())
}

/// Values a mutation may write in place of one.
fn junk() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("0".to_string()),
        Just("-1.0".to_string()),
        Just("1e308".to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("\"text\"".to_string()),
        Just("[]".to_string()),
        Just("[1, \"a\"]".to_string()),
        Just("{ from = 1, to = 0, step = 1 }".to_string()),
        Just("{ from = 1, to = 2, n = 0 }".to_string()),
        Just("{ from = 1, to = 2 }".to_string()),
        Just("true".to_string()),
        Just("[[1]]".to_string()),
        any::<f64>().prop_map(|x| format!("{x:e}")),
        "[a-z_]{0,8}".prop_map(|s| format!("\"{s}\"")),
    ]
}

#[derive(Debug, Clone)]
enum Mutation {
    DeleteLine(usize),
    DuplicateLine(usize),
    ReplaceValue(usize, String),
    InsertKey(usize, String, String),
    Truncate(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (0usize..60).prop_map(Mutation::DeleteLine),
        (0usize..60).prop_map(Mutation::DuplicateLine),
        (0usize..60, junk()).prop_map(|(l, v)| Mutation::ReplaceValue(l, v)),
        (0usize..60, "[a-z_.]{1,12}", junk()).prop_map(|(l, k, v)| Mutation::InsertKey(l, k, v)),
        (0usize..2000).prop_map(Mutation::Truncate),
    ]
}

fn apply(text: &str, m: &Mutation) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let n = lines.len();
    if n == 0 {
        return format!("x = {m:?}");
    }
    match m {
        Mutation::DeleteLine(l) => {
            lines.remove(l % n);
        }
        Mutation::DuplicateLine(l) => {
            let line = lines[l % n].clone();
            lines.insert(l % n, line);
        }
        Mutation::ReplaceValue(l, v) => {
            let line = &mut lines[l % n];
            if let Some(eq) = line.find('=') {
                *line = format!("{}= {v}", &line[..eq]);
            }
        }
        Mutation::InsertKey(l, k, v) => lines.insert(l % (n + 1), format!("{k} = {v}")),
        Mutation::Truncate(at) => {
            let joined = lines.join("\n");
            let mut cut = (*at).min(joined.len());
            while !joined.is_char_boundary(cut) {
                cut -= 1;
            }
            return joined[..cut].to_owned();
        }
    }
    lines.join("\n")
}

proptest! {
    // A fixed seed, so that CI runs the same cases every time.
    #![proptest_config(ProptestConfig {
        cases: 300,
        rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed_b0b5),
        ..ProptestConfig::default()
    })]

    #[test]
    fn mutated_study_files_never_panic_and_name_a_key(ms in proptest::collection::vec(mutation(), 1..4)) {
        let mut text = paper();
        for m in &ms {
            text = apply(&text, m);
        }
        judge(&text)?;
    }

    #[test]
    fn random_text_never_panics(text in "[a-z_=\\[\\]{}\", .0-9\\n#-]{0,200}") {
        let src = Source::from_text("random.toml", text.clone());
        let dir = studies_dir();
        let _ = resolve_study(&src, &dir, false);
    }
}
