# Thesis Example 5.3: a point finger (isotropic spring k = 85 N/m, f_n = 2.5 N, mu_s = 0.45, mu_k = 0.367)
# dragged along an L, given by the frame path's vertices only.
# pingrasp slide examples/slides/ex5_3.yaml [--png slide.png] [--csv slide.csv] [--json]
# Events (docs/sliding.md): slip at r_e,y = 26.764 mm, stop at r_y = 10.794 mm, re-slide at r_e,x = 7.659 mm.
stiffness: 85                 # N/m: a number (isotropic), the diagonal entries, or a k x k matrix
reference:                    # frame samples [x, y] in m (a soft finger adds phi: [x, y, phi])
  - [0, 0.040]
  - [0, 0]
  - [0.05, 0]
samples_per_segment: 200      # resample each segment for the output
f_n: 2.5                      # N: a number or one value per reference sample
mu: 0.45                      # static
mu_k: 0.367                   # kinetic (optional: defaults to mu)
