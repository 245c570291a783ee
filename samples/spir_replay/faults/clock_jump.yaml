# The paper's SPIR link from a robot whose clock steps forward one hour at
# robot time 20 s (an NTP step, say): everything stamped from then on is
# 3600 s later than the station expects.
name: clock-jump
base: paper-spir
clock_jump: {at: 20, by: 3600}
