//! What the depth-histogram check adds to reading each cached table, and
//! each file's payload CRC-32 beside the committed one (`GOLDEN_CRC` in
//! `tables/cache.rs`, to be updated from here when a layout changes):
//! `cargo run --release --example table_check_cost` (reads the tables in
//! `$MANIPLA_CACHE` or the user cache; builds nothing).

use manipla_cube::tables::cache::{self, Golden};
use manipla_cube::tables::default_cache_dir;
use manipla_cube::tables::pruning::{CORNER_PDB_FILE, CORNSLICE_FILE, LARGE_FILE, PHASE1_FILE, PHASE2_FILE};
use std::time::Instant;

fn main() {
    let dir = default_cache_dir();
    for file in [PHASE1_FILE, PHASE2_FILE, CORNSLICE_FILE, CORNER_PDB_FILE, LARGE_FILE] {
        let path = file.path(&dir);
        let t0 = Instant::now();
        let Ok(bytes) = std::fs::read(&path) else {
            println!("{:<20} not in {}", file.name, dir.display());
            continue;
        };
        let read = t0.elapsed();
        let t1 = Instant::now();
        let crc = crc32fast::hash(&bytes[64..]);
        let checksum = t1.elapsed();
        let bits = match file.golden {
            Golden::Mod3(_) => 2,
            Golden::Depth4(_) => 4,
            _ => 8,
        };
        // The fastest of five runs: the machine may be shared.
        let mut histogram = std::time::Duration::MAX;
        let mut counts = Vec::new();
        for _ in 0..5 {
            let t2 = Instant::now();
            counts = cache::value_counts(&bytes[64..], file.entries, bits);
            histogram = histogram.min(t2.elapsed());
        }
        // The whole check as a load makes it, and the same without the histogram (as before it was
        // checked): the fastest of three each, alternated, so that both see the same page cache.
        let (mut whole, mut unchecked) = (std::time::Duration::MAX, std::time::Duration::MAX);
        let mut state = cache::FileState::Missing;
        for _ in 0..3 {
            let t3 = Instant::now();
            state = cache::state(&dir, &file);
            whole = whole.min(t3.elapsed());
            let t4 = Instant::now();
            cache::state(&dir, &cache::TableFile { golden: Golden::None, ..file });
            unchecked = unchecked.min(t4.elapsed());
        }
        let golden = cache::golden_crc(&file).map_or("none".to_string(), |c| format!("{c:08x}"));
        println!(
            "{:<20} {:>7.1} MiB: read {:>7.1} ms, CRC-32 {:>6.1} ms, histogram {:>6.1} ms; cache::read in all {:>7.1} ms, without the histogram {:>7.1} ms ({state:?}, crc {crc:08x}, committed {golden}, {} values)",
            file.name,
            bytes.len() as f64 / (1 << 20) as f64,
            read.as_secs_f64() * 1e3,
            checksum.as_secs_f64() * 1e3,
            histogram.as_secs_f64() * 1e3,
            whole.as_secs_f64() * 1e3,
            unchecked.as_secs_f64() * 1e3,
            counts.len()
        );
    }
}
