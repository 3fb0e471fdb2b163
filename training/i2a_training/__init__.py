"""Training of Imagine2Act / 3D Diffuser Actor policies with the official
objective on the project's PyTorch reference model (exporter/i2a_reference).

data        demonstrations of the simulated world (docs/world.md) as chunks
model       trainable parameters, initialisation, optimiser groups, the
            training-mode forward pass
losses      the DDPM noise-prediction loss and the soft pose consistency loss
checkpoint  the official checkpoint format, read by exporter/i2a-export
evaluate    held-out keypose errors with the reference's 100-step sampler
train       the loop, the report and the loss curves; cli its command line

See docs/training.md.
"""
