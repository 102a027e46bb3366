//! Entry point of the Web Worker (built by trunk from `data-bin="worker"`).

fn main() {
    #[cfg(target_arch = "wasm32")]
    {
        console_error_panic_hook::set_once();
        app::worker::start();
    }
}
