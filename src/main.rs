//! The `sweetspot` binary: parse, run, map errors to exit codes.

use clap::Parser;

use sweetspot::errln;

fn main() {
    // Before any thread starts: SIGINT/SIGTERM remove the temporaries of unfinished outputs.
    sweetspot::process::install_signal_cleanup();
    sweetspot::engine::gpu::context::quiet_vulkan_layers();
    let cli = match sweetspot::cli::Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                e.exit();
            }
            // One line: clap's first line names the flag and the value.
            let text = e.render().to_string();
            let line = text.lines().next().unwrap_or("error: bad arguments");
            errln!("{}", cut_quoted(line));
            std::process::exit(2);
        }
    };
    if let Err(e) = sweetspot::cli::run(cli) {
        if e.is_broken_pipe() {
            // stdout was closed by the reader (`| head`): a quiet end, as for printed lines.
            sweetspot::process::exit_clean(0);
        }
        errln!("error: {e}");
        sweetspot::process::exit_clean(e.exit_code());
    }
}

/// clap's line with every quoted value cut to 60 characters (a pasted file is not echoed).
fn cut_quoted(line: &str) -> String {
    line.split('\'')
        .enumerate()
        .map(|(i, part)| {
            if i % 2 == 1 {
                sweetspot::error::short(part)
            } else {
                part.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("'")
}
