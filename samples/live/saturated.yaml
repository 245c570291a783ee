# The paper's SPIR link with the camera offering more than the image stream
# carries: a frame every 0.1 s at quality 50 (~25-40 kB at 640x480) into
# 256 kbit/s, about 1 s a frame. The robot's transmitter keeps the newest
# waiting frame (docs/live-link.md), so images arrive late but not queued;
# the states, on their own stream, keep the paper's 0.02 s and 0.5 s.
name: paper-spir-saturated
base: paper-spir
images: {interval: 0.1, bit_rate: 256000}
