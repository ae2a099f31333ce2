//! The planner's inner loop allocates nothing of its own: after the first decision,
//! a search allocates only what its world copies (one per iteration) and option
//! starts (one per execution, the option's monitors) allocate, plus the names of
//! the properties that end options. Counted by a global allocator, so this test
//! binary holds nothing else.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};

use wisemove_options::{execute_option, Hierarchy, HierarchyConfig};
use wisemove_planning::{Mcts, MctsParams};
use wisemove_worlds::scenario::MAX_OTHERS;
use wisemove_worlds::{Scenario, World};

struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn a_decision_allocates_only_world_copies_and_option_starts() {
    let h = Hierarchy::build(&HierarchyConfig::programmed()).unwrap();
    let mut sc = Scenario::default();
    sc.traffic.min_others = MAX_OTHERS;
    sc.traffic.max_others = MAX_OTHERS;
    let mut world = World::new(sc).unwrap();
    world.reset(1);
    let mut m = Mcts::new(MctsParams {
        iterations: 50,
        ..MctsParams::default()
    })
    .unwrap();
    let (mut total, mut copies, mut executions) = (0, 0, 0);
    for decision in 0..6 {
        if world.is_over() {
            break;
        }
        let available = h.available(&world);
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        let r = m.search(&h, &world, available).unwrap();
        let allocations = ALLOCATIONS.load(Ordering::Relaxed) - before;
        let s = m.stats();
        eprintln!(
            "decision {decision}: {allocations} allocations, {} iterations, {} executions",
            s.iterations, s.executions
        );
        if decision > 0 {
            total += allocations;
            copies += u64::from(s.iterations);
            executions += u64::from(s.executions);
        }
        execute_option(&h, &mut world, r.chosen, |_, _| {}).unwrap();
    }
    assert!(copies > 0);
    // one allocation per world copy and per option start; a few more for the names
    // of properties and outcomes that end options
    assert!(
        total <= copies + executions + executions / 4,
        "{total} allocations for {copies} world copies and {executions} option executions"
    );
}
