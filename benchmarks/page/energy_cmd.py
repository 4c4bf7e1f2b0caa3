import timeit
from skfem_crbf.scenes import pendulum_system
from skfem_crbf.kernels import strain_energy
for el in ("ancf24", "crbf18", "linbeam18", "crbf12"):
    s = pendulum_system(el, 55, "thin")
    E = s.model.element_coordinates(s.ancf(s.p_ref[s.free] * 1.001))
    t = {b: min(timeit.repeat(lambda: strain_energy(E, s.model.rules, backend=b), number=20, repeat=5)) / 20
         for b in ("numpy", "numba")}
    print(f"{el:9s} 55 elements: strain energy numpy {1e3 * t['numpy']:.3f} ms, numba {1e3 * t['numba']:.3f} ms "
          f"per sample; 201 samples: {201 * t['numpy']:.3f} s -> {201 * t['numba']:.3f} s")
