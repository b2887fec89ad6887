# Tissue materials for the FEM model. Each material gives density_kg_m3, poisson_ratio and exactly
# one of youngs_modulus_pa or shear_modulus_pa (a rheometer's G; then E = 2 G (1 + nu)), and
# optionally law: svk | neo_hookean (absent: svk, Saint-Venant-Kirchhoff). Both laws use these as
# their small-strain constants; neo_hookean is the compressible neo-Hooke of CalculiX/Abaqus with
# C10 = mu / 2 and D1 = 2 / K, K = E / (3 (1 - 2 nu)), and holds deep compression where SVK softens
# (decision 0205). Both need nu < 0.5.
# Source: seed paper 000 (RGB-D + FEM), Table 1 "Mechanical properties of the tested materials"
# (G measured on a parallel-plate rheometer in the linear viscoelastic range, nu chosen per tissue).
materials:
  sponge:
    density_kg_m3: 14.3        # Table 1
    youngs_modulus_pa: 76261   # Table 1
    poisson_ratio: 0.30        # Table 1
    law: neo_hookean           # decision 0307: SVK inverts under the presses that reach red
  kidney:                      # porcine kidney
    density_kg_m3: 1000        # Table 1
    youngs_modulus_pa: 1500    # Table 1
    poisson_ratio: 0.45        # Table 1
    law: neo_hookean           # decision 0307
  brain:                       # calf brain
    density_kg_m3: 1000        # Table 1
    youngs_modulus_pa: 1085    # Table 1
    poisson_ratio: 0.48        # Table 1
    law: neo_hookean           # decision 0307
