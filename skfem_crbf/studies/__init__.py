"""Studies: Tables 2-7, convergence, CPU time, stability, the advisor, sweeps, the report
and the generated result pages. Imports: every layer below.
"""
