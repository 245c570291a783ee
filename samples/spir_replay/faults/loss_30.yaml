# The paper's SPIR link with 30 % of images and poses lost, independently.
name: loss-30
base: paper-spir
images: {loss: 0.3}
poses: {loss: 0.3}
