//! `pendulab completions SHELL` and `pendulab man`: the shell completion script and the
//! manual page, both generated from the command line's own definition (clap_complete,
//! clap_mangen), so they list every subcommand and flag of this build.

use clap::Args;

use crate::cli::output::Out;
use crate::error::{Error, Result};

#[derive(Debug, Args)]
pub struct CompletionsArgs {
    /// The shell: bash, zsh, fish, elvish or powershell.
    #[arg(value_enum)]
    pub shell: clap_complete::Shell,
}

#[derive(Debug, Args)]
pub struct ManArgs {}

/// Print the completion script of `command` for `shell` on standard output.
pub fn completions(shell: clap_complete::Shell, command: &mut clap::Command) -> Result<()> {
    let mut buf = Vec::new();
    clap_complete::generate(shell, command, "pendulab", &mut buf);
    let mut out = Out::stdout();
    out.text(String::from_utf8_lossy(&buf))?;
    out.finish()
}

/// Print the manual page (roff) of `command` on standard output.
pub fn man(command: clap::Command) -> Result<()> {
    let mut buf = Vec::new();
    clap_mangen::Man::new(command)
        .render(&mut buf)
        .map_err(|e| Error::io("cannot render the manual page", e))?;
    let mut out = Out::stdout();
    out.text(String::from_utf8_lossy(&buf))?;
    out.finish()
}
