//! List the stores and message kinds in an `.rrd` file (a debugging aid for recordings).
//! Run: `cargo run --release --example rrd_stores -- FILE.rrd`
fn main() {
    let path = std::env::args().nth(1).expect("an .rrd path");
    let s = heliotwist::viz::rerun_adapter::read_rrd(std::path::Path::new(&path)).expect("decodes");
    println!(
        "{} messages, {} blueprint stores, {} blueprint chunks",
        s.messages, s.blueprint_stores, s.blueprint_chunks
    );
    for st in &s.stores {
        println!("store {st}");
    }
    for (e, n) in &s.chunks_per_entity {
        println!("{n:>6}  {e}");
    }
}
