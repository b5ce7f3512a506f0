use speedbump::samples::{sx3255dr434c, type_b};
use speedbump::sim::{Plant, Settings, Workspace, run_case};
#[test]
fn dbg() {
    let plant = Plant::new(sx3255dr434c().with_payload(12_500.0), 1e-3).unwrap();
    let mut ws = Workspace::default();
    run_case(
        &plant,
        &vec![type_b(); 3],
        7.0 / 3.6,
        &Settings::default(),
        &mut ws,
    );
}
