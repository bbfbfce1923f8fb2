//! The `rocktrack` command line (work in progress).

fn main() {
    println!("rocktrack: not yet implemented");
}
