//! The `eaiw` binary: parses the command line and hands it to the library.

use clap::Parser;

fn main() {
    let cli = eaiw::cli::Cli::parse();
    if let Err(failure) = eaiw::cli::run(cli) {
        if !failure.message.is_empty() {
            eprintln!("error: {}", failure.message);
        }
        std::process::exit(failure.code);
    }
}
