"""TOML generators for the beam/truss verification tests (straight uniform members)."""
import numpy as np
def beam_toml(n, L=2.0, axis=(1,0,0), support="clamp", mass="consistent", E=7e10, G=2.7e10, rho=2700.0,
              A=1e-3, Iy=2e-7, Iz=3e-7, J=4e-7, orient=None, shear=False, Asy=None, Asz=None, extra=""):
    ax=np.array(axis,float); ax/=np.linalg.norm(ax)
    lines=["[airframe]", 'junction = "n0"', f'mass_matrix = "{mass}"', "[nodes]"]
    for i in range(n+1):
        p=ax*L*i/n
        lines.append(f"n{i} = [{float(p[0])!r}, {float(p[1])!r}, {float(p[2])!r}]")
    lines += ["[materials.m]", f"E = {E}", f"G = {G}", f"rho = {rho}", "[sections.s]", f"A = {A}", f"Iy = {Iy}", f"Iz = {Iz}", f"J = {J}"]
    if Asy: lines += [f"Asy = {Asy}", f"Asz = {Asz}"]
    lines += ["[[beams]]", "members = [" + ", ".join(f'["n{i}", "n{i+1}"]' for i in range(n)) + "]",
              'material = "m"', 'section = "s"']
    if orient is not None: lines.append(f"orientation = {list(orient)}")
    if shear: lines.append("shear = true")
    if support == "clamp":
        lines += ["[[supports]]", 'node = "n0"']
    elif support == "pinned":
        lines += ["[[supports]]", 'node = "n0"', 'dofs = ["x","y","z","rx"]', "[[supports]]", f'node = "n{n}"', 'dofs = ["y","z"]']
    return "\n".join(lines) + "\n" + extra
