# The paper's experiment with modelled operators (docs/study.md): 8 subjects,
# the paper's three displays and prediction (A front camera, B existing
# SPIR, C SPIR with zoom and lines, D C with prediction), one lap each in a
# balanced Latin-square order, over the paper's links (docs/spec.md §7).
# Modelled operators are a model of an operator, not people.
name: paper-modelled
seed: 1
operators: model
subjects: 8
conditions: [A, B, C, D]
trials_per_condition: 1
practice_laps: 0
time_limit: 1500
front_link: paper-front
spir_link: paper-spir
display: {width: 1280, height: 720, rate: 30}
log_images: true
