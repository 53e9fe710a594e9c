"""One module per verb group; each exposes ``register(app)``."""
