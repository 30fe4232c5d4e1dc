//! `lfd`: the command line of lfd. See `lfd --help` and [`lfd_cli`].

use std::io::Write;
use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = lfd_cli::Cli::parse();
    match lfd_cli::run(&cli) {
        Ok(out) => {
            let text = if cli.json {
                out.to_json()
            } else {
                out.to_string()
            };
            match writeln!(std::io::stdout().lock(), "{text}") {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("error: cannot write to stdout: {e}");
                    ExitCode::FAILURE
                }
            }
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
