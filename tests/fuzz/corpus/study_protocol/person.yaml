# A study with people, as the paper ran it: each subject drives every display
# three times (the paper's A, B, C, and D with prediction), after one
# practice lap, in a balanced Latin-square order. A lap is about 250 m at up
# to 1 m/s: plan about an hour per subject, with breaks between trials (each
# waits on its instruction screen).
#
# Input: the first joystick SDL finds (spir_study --joystick N picks another,
# -1 the keyboard). `spir_study --list-inputs` shows a device's axes live, to
# fill in `input` below. This mapping is a steering wheel with separate
# pedals (e.g. a Logitech wheel: wheel axis 0, throttle 1 and brake 2 at rest
# +1); for a game controller's left stick use steering_axis: 0,
# throttle_axis: 1, pedals: false.
name: paper-people
seed: 1
operators: person
subjects: 8
conditions: [A, B, C, D]
trials_per_condition: 3
practice_laps: 1
time_limit: 900
front_link: paper-front
spir_link: paper-spir
display: {width: 1280, height: 720, rate: 30}
log_images: true
input:
  steering_axis: 0
  throttle_axis: 1
  brake_axis: 2
  pedals: true
  invert_steering: false
  deadzone: 0.05
