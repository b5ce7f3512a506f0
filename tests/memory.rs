//! Memory of a sweep: what a run holds beyond its result rows does not grow with the number of
//! cases, and each case keeps only its summary row (no time series), measured with a counting
//! allocator.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};

use speedbump::run::{Par, run_cases};
use speedbump::study::load_study;

struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every call is forwarded to the system allocator unchanged; only sizes are counted.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let now = LIVE.fetch_add(layout.size(), Relaxed) + layout.size();
            PEAK.fetch_max(now, Relaxed);
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        LIVE.fetch_sub(layout.size(), Relaxed);
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Held by each test, so that one test's allocations are not counted in another's.
static ALONE: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// `(bytes kept, transient peak above what is kept)` for the first `n` cases.
fn measure(n: usize) -> (usize, usize) {
    let study =
        load_study(&Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/grid.toml")).unwrap();
    let cases: Vec<_> = study.cases().into_iter().take(n).collect();
    let before = LIVE.load(Relaxed);
    PEAK.store(before, Relaxed);
    let rows = run_cases(&study, &cases, Par::Seq, &|| {}).unwrap();
    let peak = PEAK.load(Relaxed);
    let kept = LIVE.load(Relaxed) - before;
    assert_eq!(rows.len(), n);
    drop(rows);
    (kept, peak - before - kept)
}

#[test]
fn memory_beyond_the_rows_is_flat_in_the_number_of_cases() {
    let _alone = ALONE
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    // Once-only allocations (thread-local buffers, lazily built tables) out of the way first.
    measure(10);
    let (kept_small, transient_small) = measure(242);
    let (kept_large, transient_large) = measure(2420);
    // Each further case keeps its summary row and nothing else: one time series alone would be
    // ~7 400 samples × 10 outputs × 8 bytes = 590 kB.
    let per_case = (kept_large - kept_small) as f64 / (2420 - 242) as f64;
    assert!(per_case < 4096.0, "{per_case} bytes kept per case");
    // The working memory of the run (plants, workspace buffers) does not grow with the cases.
    assert!(
        transient_large <= transient_small + transient_small / 5 + 64 * 1024,
        "transient peak {transient_small} B for 242 cases, {transient_large} B for 2 420"
    );
    eprintln!(
        "kept per case: {per_case:.0} B; transient peak above the rows: {transient_small} B \
         (242 cases), {transient_large} B (2 420 cases)"
    );
}

/// `(bytes kept, peak above them)` of a streamed run of `n` crossings
/// (`common::crossings_file`) whose rows go to a sink that drops them, as `speedbump study`
/// writes them to its tables.
fn measure_streamed(n: usize) -> (i64, i64) {
    let dir = tempfile::tempdir().unwrap();
    let file = common::crossings_file(dir.path(), "streamed", n / 2, "");
    let study = load_study(&file).unwrap();
    let never = std::sync::atomic::AtomicBool::new(false);
    let before = LIVE.load(Relaxed);
    PEAK.store(before, Relaxed);
    let run =
        speedbump::pipeline::run_streamed(&study, None, Par::Seq, &|| {}, &never, &mut |_rows| {
            Ok::<(), speedbump::pipeline::PipelineError>(())
        })
        .unwrap();
    let peak = PEAK.load(Relaxed) as i64;
    // What the run released of what was live before it counts against what it keeps.
    let kept = LIVE.load(Relaxed) as i64 - before as i64;
    assert_eq!((run.rows.len(), run.digest.len()), (0, n));
    drop(run);
    (kept, peak - before as i64 - kept)
}

/// A run written as it goes keeps a few numbers a case (its digest) and holds one block of
/// rows at a time: twice the cases keep at most 128 bytes more a case, and the peak above what
/// is kept does not grow.
#[test]
fn a_streamed_run_keeps_a_few_numbers_a_case() {
    use speedbump::run::BLOCK;
    let _alone = ALONE
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    measure_streamed(10);
    let (n_small, n_large) = (2 * BLOCK, 4 * BLOCK);
    let (kept_small, transient_small) = measure_streamed(n_small);
    let (kept_large, transient_large) = measure_streamed(n_large);
    let per_case = (kept_large - kept_small) as f64 / (n_large - n_small) as f64;
    assert!(per_case <= 128.0, "{per_case} bytes kept per case");
    assert!(kept_small > 0 && transient_small > 0);
    assert!(
        transient_large <= transient_small + transient_small / 10 + 64 * 1024,
        "transient peak {transient_small} B for {n_small} cases, {transient_large} B for \
         {n_large}"
    );
    eprintln!(
        "streamed: kept per case: {per_case:.0} B; transient peak above them: \
         {transient_small} B ({n_small} cases), {transient_large} B ({n_large} cases)"
    );
}
