name: everything
base: paper-front
jpeg_quality: 20
clock_offset: -3.5
command_delay: 0.25
images:
  interval: 0.7
  latency: 1.2
  bit_rate: 64000
  jitter: 0.1
  loss: 0.05
  burst: {p_enter: 0.01, p_leave: 0.3}
  reorder: 0.1
  reorder_delay: 0.5
  duplicate: 0.05
  duplicate_delay: 0.1
  outages: [[5, 6], [30, 31.5]]
