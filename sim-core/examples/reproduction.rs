//! Prints the reproduction report: `cargo run -p sim-core --example reproduction`.

fn main() {
    match sim_core::report::reproduction::reproduction_report() {
        Ok(items) => {
            println!(
                "{:<18} {:<58} {:>12} {:>14} {:>9}  verdict",
                "source", "quantity", "printed", "ours", "ratio"
            );
            for i in items {
                println!(
                    "{:<18} {:<58} {:>12.5} {:>14.6} {:>9.4}  {:?}  [{}]",
                    i.source, i.quantity, i.printed, i.ours, i.ratio, i.verdict, i.unit
                );
            }
        }
        Err(e) => {
            eprintln!("reproduction report failed: {e}");
            std::process::exit(1);
        }
    }
}
