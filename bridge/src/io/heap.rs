//! The bridge's own heap, counted by its allocator: what the coupling holds in memory (its buffers, the mesh it
//! was handed, the particles it routes), apart from OpenFOAM's, LAMMPS's and the C libraries' allocations.
//! Two relaxed atomic additions per allocation: no measurable cost.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};

/// The system allocator, counting the bytes it holds for the bridge.
pub struct Counting;

static CURRENT: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

fn grew(bytes: usize) {
    let now = CURRENT.fetch_add(bytes, Relaxed) + bytes;
    PEAK.fetch_max(now, Relaxed);
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = System.alloc(layout);
        if !p.is_null() {
            grew(layout.size());
        }
        p
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let p = System.alloc_zeroed(layout);
        if !p.is_null() {
            grew(layout.size());
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, layout: Layout) {
        System.dealloc(p, layout);
        CURRENT.fetch_sub(layout.size(), Relaxed);
    }
    unsafe fn realloc(&self, p: *mut u8, layout: Layout, size: usize) -> *mut u8 {
        let q = System.realloc(p, layout, size);
        if !q.is_null() {
            if size > layout.size() {
                grew(size - layout.size());
            } else {
                CURRENT.fetch_sub(layout.size() - size, Relaxed);
            }
        }
        q
    }
}

/// Bytes the bridge holds now, and the most it has held (B).
pub fn bytes() -> (usize, usize) {
    (CURRENT.load(Relaxed), PEAK.load(Relaxed))
}

#[cfg(test)]
mod tests {
    /// A 1 MB buffer counts while it lives (other tests' threads allocate too: only lower bounds hold).
    #[test]
    fn the_count_follows_allocations() {
        let buffer = vec![1u8; 1 << 20];
        let (now, peak) = super::bytes();
        assert!(now >= buffer.len() && peak >= now, "{now} {peak}");
    }
}
