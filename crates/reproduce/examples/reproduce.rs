//! `rotorsweep reproduce` without the main binary:
//! `cargo run --release -p rotorsweep-reproduce --example reproduce -- --out docs`.

use clap::Parser;
use rotorsweep_reproduce::{run, ReproduceArgs};

#[derive(Parser)]
#[command(
    name = "reproduce",
    about = "Reproduce the seed paper's figures and write REPRODUCTION.md"
)]
struct Cli {
    #[command(flatten)]
    args: ReproduceArgs,
}

fn main() {
    let cli = Cli::parse();
    match run(&cli.args.options()) {
        Ok(s) => println!(
            "{} ({} figures, {} points, {:.1} s)",
            s.report.display(),
            s.figures.len(),
            s.points,
            s.seconds
        ),
        Err(e) => {
            eprintln!("reproduce: {e}");
            std::process::exit(1);
        }
    }
}
