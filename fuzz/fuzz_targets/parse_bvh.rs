//! Fuzzes the BVH reader: any bytes end in a clip or an error, never a panic, a hang or an
//! allocation out of proportion to the input. A clip that parses must survive the rest of
//! loading (roles, units) and round-trip through the writer.
#![no_main]

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use agewalk_fuzz::motion::{self, bvh};
use libfuzzer_sys::fuzz_target;

/// Counts live bytes and the peak since the last reset.
struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let now = LIVE.fetch_add(layout.size(), Ordering::Relaxed) + layout.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        LIVE.fetch_sub(layout.size(), Ordering::Relaxed);
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

/// The reader may hold this many bytes per input byte (plus a small fixed floor).
const BYTES_PER_INPUT_BYTE: usize = 64;
const FLOOR: usize = 4 << 20;

fuzz_target!(|data: &[u8]| {
    let before = LIVE.load(Ordering::Relaxed);
    PEAK.store(before, Ordering::Relaxed);
    let parsed = bvh::parse_bytes(data);
    let peak = PEAK.load(Ordering::Relaxed) - before;
    assert!(
        peak <= BYTES_PER_INPUT_BYTE * data.len() + FLOOR,
        "parsing {} bytes allocated {peak} bytes at the peak",
        data.len()
    );
    let clip = match parsed {
        Ok(clip) => clip,
        Err(e) => {
            // Every error names a line (0 only for whole-input problems) and formats.
            let _ = e.to_string();
            return;
        }
    };
    assert!(!clip.skeleton().is_empty(), "a clip has a root joint");
    // The writer's text reads back to the same skeleton and frame count.
    let text = bvh::write(&clip);
    let again = bvh::parse(&text).expect("the writer's output parses");
    assert_eq!(again.skeleton().len(), clip.skeleton().len());
    assert_eq!(again.frame_count(), clip.frame_count());
    // The rest of loading: roles and units end in a clip or an error.
    let _ = motion::prepare(clip, &motion::LoadOptions::default(), None);
});
