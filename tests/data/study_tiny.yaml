# A tiny modelled study for the CTest pipeline (spir_study -> spir_stats ->
# spir_report -> headless Chromium): 2 subjects x 2 conditions, one whole
# lap each, frames at 10 Hz, no images in the logs.
name: tiny
seed: 5
operators: model
subjects: 2
conditions: [B, C]
time_limit: 900
display: {rate: 10}
log_images: false
