//! `sweetspot explore`: the parametric explorer in a browser (src/explore).

use std::net::IpAddr;

use clap::Args;

#[derive(Debug, Args)]
pub struct ExploreArgs {
    /// Port to listen on (0: any free port; the URL printed says which).
    #[arg(long, default_value_t = 8787)]
    pub port: u16,
    /// Open the page in the desktop's browser.
    #[arg(long)]
    pub open: bool,
    /// Address to listen on. The default serves this machine only; any other address makes
    /// the page reachable from the network (warned on stderr).
    #[arg(long, default_value = "127.0.0.1", value_name = "ADDR")]
    pub bind: IpAddr,
}

pub fn run(args: ExploreArgs) -> crate::Result<()> {
    crate::explore::serve(&crate::explore::Options {
        bind: args.bind,
        port: args.port,
        open: args.open,
    })
}
