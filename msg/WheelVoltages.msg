# Armature voltages E = [e_D e_E]ᵀ commanded to the two motor controllers.
Header header
float64 right   # e_D [V]
float64 left    # e_E [V]
bool enable     # the Enable flag; false: bridges off, the wheels coast (the voltages are not
                # applied; nothing here sets the Brake flag)
