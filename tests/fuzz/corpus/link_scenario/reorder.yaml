# The paper's SPIR link with messages overtaking each other: 30 % of images
# held back 2 s (longer than the 1.4 s interval), 20 % of poses held 0.1 s.
name: reorder
base: paper-spir
images: {reorder: 0.3, reorder_delay: 2.0}
poses: {reorder: 0.2, reorder_delay: 0.1}
