//! rocktrack's project tasks (placeholder until the foundation issue lands the real xtask).

fn main() {
    println!("xtask: nothing yet");
}
