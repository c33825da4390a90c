"""helicosim rotor model: rotor blades in the rotating frame driven by hub motion.

Xiong & Yu, section 2: blade equations of motion (eq. 30) written in the rotating
hub frame R1, driven by the junction motion of the hub (eq. 16, Appendix E), with
quasi-steady aerodynamics (eqs. 20-28, Appendix F) and an inflow model. The
periodic response is found by quasi-linearization (section 2.8, eq. 31); time
marching handles transients.

This package is copied into the rotor FMU under a hashed name: use only
relative imports inside it.
"""
