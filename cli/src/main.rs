//! `foa`: FOA Lab on the command line, over the same sim-core API as the browser app.
//! `foa export` takes the loop's controller to the bench (C, Rust, python-control).
//!
//! Every failure is a message on standard error and an exit status, never a panic:
//! - 0: success, also when standard output is closed early (`foa … | head`);
//! - 2: usage: an unknown option or a bad argument value (clap's status for its own errors);
//! - 3: data: a file that cannot be used (not UTF-8, over 32 MiB, a CSV problem named by
//!   line and column, or data a fit cannot use);
//! - 4: I/O: a file that cannot be opened, read or written.
//!
//! Files are read through the same parser as the browser's (BOM, separators, decimal commas,
//! jitter, gaps, decimation); its notes on what it read and changed go to standard error, or
//! into the `--json` output.

mod args;
mod cmd;
mod common;

use args::{Cli, Command};
use clap::Parser;
use common::{errln, stdout_failure, Failure};
use std::io::Write;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // Help and version (status 0) or a usage error (2); a closed pipe is no matter.
            let _ = e.print();
            return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
        }
    };
    let result = match cli.command {
        Command::Generate {
            plant,
            kind,
            axis,
            level_a,
            hold_s,
            sweep,
            duration_s,
            noise_mm,
            seed,
            out,
        } => cmd::generate::run(
            &plant, kind, axis, level_a, hold_s, sweep, duration_s, noise_mm, seed, out,
        ),
        Command::Identify {
            files,
            model,
            method,
            output,
            input,
            unit,
            raw_m_per_unit,
            residuals_csv,
            frequency,
            json,
            out,
            plant,
        } if frequency.frequency_domain => cmd::sweep::run(
            &files,
            &model,
            &method,
            (output, input),
            unit,
            raw_m_per_unit,
            residuals_csv,
            &frequency,
            out.map(|path| (path, plant)),
            json,
        ),
        Command::Identify {
            files,
            model,
            method,
            output,
            input,
            unit,
            raw_m_per_unit,
            residuals_csv,
            out,
            plant,
            json,
            ..
        } => cmd::identify::run(
            &files,
            &model,
            &method,
            output,
            input,
            unit,
            raw_m_per_unit,
            residuals_csv,
            out.map(|path| (path, plant)),
            json,
        ),
        Command::ForceLaw { files, axis, json } => cmd::force_law::run(&files, axis, json),
        Command::Export {
            controller,
            structure,
            plant,
            decoupler,
            rate_hz,
            method,
            prewarp_hz,
            format,
            fixed_point,
            coefficient_bits,
            input_full_scale_m,
            output_full_scale_a,
            prefix,
            horizon_s,
            out,
            json,
        } => cmd::export::run(
            &controller,
            structure,
            &plant,
            decoupler,
            rate_hz,
            method,
            prewarp_hz,
            format,
            fixed_point,
            coefficient_bits,
            (input_full_scale_m, output_full_scale_a),
            &prefix,
            horizon_s,
            &out,
            json,
        ),
        Command::Decouple {
            x_step,
            y_step,
            model,
            json,
        } => cmd::decouple::run(x_step, y_step, model, json),
        Command::Tune {
            cost,
            structure,
            start,
            restarts,
            seed,
            horizon_s,
            disturbance_x_n,
            disturbance_y_n,
            current_penalty,
            aperture_penalty,
            decoupler,
            plant,
            compare,
            tradeoff,
            robust_draws,
            quantile,
            max_iterations,
            progress,
            json,
        } => cmd::tune::run(
            cost,
            structure,
            &start,
            restarts,
            seed,
            horizon_s,
            (disturbance_x_n, disturbance_y_n),
            (current_penalty, aperture_penalty),
            decoupler,
            &plant,
            compare,
            tradeoff.as_deref(),
            robust_draws.map(|d| (d, quantile)),
            max_iterations,
            progress,
            json,
        ),
        Command::Simulate {
            controller,
            structure,
            duration_s,
            disturbance_x_n,
            disturbance_y_n,
            decoupler,
            plant,
            json,
        } => cmd::simulate::run(
            &controller,
            structure,
            duration_s,
            (disturbance_x_n, disturbance_y_n),
            decoupler,
            &plant,
            json,
        ),
        Command::Margins {
            controller,
            structure,
            decoupler,
            plant,
            json,
        } => cmd::margins::run(&controller, structure, decoupler, &plant, json),
        Command::Robust {
            controller,
            structure,
            decoupler,
            plant,
            draws,
            seed,
            json,
        } => cmd::robust::run(
            &controller,
            structure,
            decoupler,
            &plant,
            (draws, seed),
            json,
        ),
        Command::Model { preset, out } => cmd::model::run(preset, out),
    };
    let result = result.and_then(|()| std::io::stdout().flush().map_err(stdout_failure));
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            match &f {
                Failure::Usage(m) | Failure::Data(m) | Failure::Io(m) => errln!("error: {m}"),
                Failure::ClosedPipe => {}
            }
            ExitCode::from(f.status())
        }
    }
}
