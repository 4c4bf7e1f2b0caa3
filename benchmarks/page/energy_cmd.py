import timeit
from skfem_crbf.forces import gram
from skfem_crbf.scenes.paper import pendulum_system
from skfem_crbf.forces.kernels import strain_energy
for el in ("ancf24", "crbf18", "linbeam18", "crbf12"):
    s = pendulum_system(el, 55, "thin")
    E = s.model.element_coordinates(s.ancf(s.p_ref[s.free] * 1.001))
    calls = {b: (lambda b=b: strain_energy(E, s.model.rules, backend=b)) for b in ("numpy", "numba")}
    calls["gram"] = lambda: gram.strain_energy(E, s.model.form)
    t = {b: min(timeit.repeat(f, number=20, repeat=5)) / 20 for b, f in calls.items()}
    print(f"{el:9s} 55 elements: strain energy per sample: numpy {1e3 * t['numpy']:.3f} ms, numba "
          f"{1e3 * t['numba']:.3f} ms, gram {1e3 * t['gram']:.3f} ms; 201 samples: {201 * t['numpy']:.3f} s -> "
          f"{201 * t['numba']:.3f} s -> {201 * t['gram']:.3f} s")
