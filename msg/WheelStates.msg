# Both wheels' latest encoder samples; header.stamp is the later of the two sample stamps.
Header header
WheelState right   # wheel D
WheelState left    # wheel E
