# The paper's method exactly (`include: paper`): the paper's ERG parameters (erg_paper.yaml), its
# terminal set alone (the energy bound E_term) and its model of the arm, the segments between the
# joint origins (link_radii: none, set by erg_paper.yaml). ergsim's default adds the terminal
# sets of the obstacles, the joint range, the speeds and the torques, and the capsules (default.yaml).
include: erg_paper.yaml
erg:
  terminal: [energy]
