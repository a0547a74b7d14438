//! The libFuzzer binary: runs the target named by `ADL_FUZZ_TARGET` (see `adl_fuzz::TARGETS`)
//! under libFuzzer, with an allocator that aborts on an allocation over
//! `adl_fuzz::MAX_ALLOCATION` (a size trusted from a file). `cargo xtask fuzz` builds and runs
//! it; with `ADL_FUZZ_SEEDS` set it first writes the target's seeds there.
#![no_main]
// libfuzzer-sys's entry point and the allocator are unsafe code; nothing else here is.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::io::Write;
use std::sync::OnceLock;

struct Bounded;

fn too_large(size: usize) -> ! {
    // No formatting machinery that could allocate: digits by hand.
    let mut digits = [0u8; 20];
    let (mut v, mut at) = (size, digits.len());
    loop {
        at -= 1;
        digits[at] = b'0' + (v % 10) as u8;
        v /= 10;
        if v == 0 {
            break;
        }
    }
    let mut err = std::io::stderr();
    let _ = err.write_all(b"adl-fuzz: an allocation of ");
    let _ = err.write_all(&digits[at..]);
    let _ = err
        .write_all(b" bytes exceeds the 64 MiB limit (a size read from the input was trusted)\n");
    std::process::abort()
}

// SAFETY: every method forwards to the system allocator with the caller's layout, after a
// size check that aborts; nothing else is touched.
unsafe impl GlobalAlloc for Bounded {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if layout.size() > adl_fuzz::MAX_ALLOCATION {
            too_large(layout.size());
        }
        // SAFETY: forwarded as is.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if layout.size() > adl_fuzz::MAX_ALLOCATION {
            too_large(layout.size());
        }
        // SAFETY: forwarded as is.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded as is.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if new_size > adl_fuzz::MAX_ALLOCATION {
            too_large(new_size);
        }
        // SAFETY: forwarded as is.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Bounded = Bounded;

static TARGET: OnceLock<&'static adl_fuzz::Target> = OnceLock::new();

fn chosen() -> &'static adl_fuzz::Target {
    TARGET.get_or_init(|| {
        let name = std::env::var("ADL_FUZZ_TARGET").unwrap_or_default();
        adl_fuzz::target(&name).unwrap_or_else(|| {
            let names: Vec<&str> = adl_fuzz::TARGETS.iter().map(|t| t.name).collect();
            eprintln!(
                "adl-fuzz: ADL_FUZZ_TARGET={name:?} is not a target ({})",
                names.join(", ")
            );
            std::process::exit(2)
        })
    })
}

libfuzzer_sys::fuzz_target!(
    init: {
        let target = chosen();
        if let Some(dir) = std::env::var_os("ADL_FUZZ_SEEDS") {
            let dir = std::path::PathBuf::from(dir);
            std::fs::create_dir_all(&dir).expect("cannot create the seed directory");
            for (name, bytes) in adl_fuzz::seeds(target.name) {
                std::fs::write(dir.join(name), bytes).expect("cannot write a seed");
            }
        }
    },
    |data: &[u8]| (chosen().run)(data)
);
