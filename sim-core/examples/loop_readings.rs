//! How the Table 5.6 controllers fare under alternative readings of the thesis's loop
//! (figure 5.7): G's output in m, cm or mm per unit input, with or without the coil lag, with
//! or without the eq 5.13 decoupler. Prints the X-axis settling time (2%) of each controller
//! or "unstable". Run: `cargo run -p sim-core --example loop_readings`.

use sim_core::analysis::{step_info, StepInfoOptions};
use sim_core::control::thesis_table_5_6;
use sim_core::Lti;

fn main() -> Result<(), sim_core::SimError> {
    println!(
        "{:<46} {:>9} {:>9} {:>9} {:>9} {:>9}",
        "reading", "ISE", "IAE", "ITSE", "ITAE", "H∞"
    );
    print!("{:<46}", "printed t_s");
    for row in thesis_table_5_6() {
        print!(" {:>9.3}", row.settling_time_s);
    }
    println!();
    for (unit, per_m) in [("m", 1.0), ("cm", 100.0), ("mm", 1000.0)] {
        for coil_lag in [false, true] {
            for mode in ["X axis alone", "coupled, no decoupler", "coupled, eq 5.13"] {
                let label = format!(
                    "G in {unit}/A, coil lag {}, {mode}",
                    if coil_lag { "on" } else { "off" },
                );
                print!("{label:<46}");
                for row in thesis_table_5_6() {
                    let mut lp = sim_core::jig::JigModel::thesis()
                        .thesis_loop(sim_core::jig::DecouplerChoice::Printed, row.controller)?;
                    lp.reading.plant_output_per_m = per_m;
                    lp.reading.coil_lag = coil_lag;
                    match mode {
                        "X axis alone" => lp = lp.without_coupling()?,
                        "coupled, no decoupler" => lp.decoupler = [[1.0, 0.0], [0.0, 1.0]],
                        _ => {}
                    }
                    let cl = lp.linear()?;
                    if cl.is_stable()? {
                        let si = step_info(&cl, 0, 0, 120.0, 12001, StepInfoOptions::default())?;
                        match si.settling_time_s {
                            Some(t) => print!(" {t:>9.3}"),
                            None => print!(" {:>9}", "—"),
                        }
                    } else {
                        print!(" {:>9}", "unstable");
                    }
                }
                println!();
            }
        }
    }
    Ok(())
}
