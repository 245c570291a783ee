# The paper's SPIR link delivering a second copy of 30 % of images and 20 %
# of poses, up to 0.2 s after the first.
name: duplicates
base: paper-spir
images: {duplicate: 0.3, duplicate_delay: 0.2}
poses: {duplicate: 0.2, duplicate_delay: 0.2}
