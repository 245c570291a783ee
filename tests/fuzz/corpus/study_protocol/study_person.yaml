# A person's session for the Xvfb test: one subject, C then A, 25 s laps
# cut by the time limit, a small window.
name: person-test
operators: person
subjects: 1
conditions: [C, A]
time_limit: 25
display: {width: 640, height: 480, rate: 30}
log_images: false
