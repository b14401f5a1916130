fn main() {
    eprintln!("fsisph: the CLI is being built");
    std::process::exit(1);
}
