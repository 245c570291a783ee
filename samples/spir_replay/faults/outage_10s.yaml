# The paper's SPIR link, dead for 10 s: nothing offered in robot time
# [15 s, 25 s) arrives.
name: outage-10s
base: paper-spir
images: {outages: [[15, 25]]}
poses: {outages: [[15, 25]]}
