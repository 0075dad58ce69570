"""ski_ocp — trajectory optimisation for ski sports.

Models (the four-link ski jumper of Hubbard et al. 1989 and the three-body skate
skier DAE), environments (aerodynamics, hill, snow), a direct-collocation optimal
control engine on Ipopt, and a CLI (`ski-ocp`).
"""

__version__ = "0.1.0"
