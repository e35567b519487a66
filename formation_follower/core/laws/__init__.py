"""The control laws of the thesis and the extensions (ring spacing, live size, feed-forward)."""
