"""gptc: the mathematics of Ding, Shi & Wei (2025), "Adaptive Global Predefined-Time Control
Method of Aerospace Aircraft" (Aerospace 12, 580), without any FMI code.

Modules: jets (exact Taylor-mode derivatives), laws (u_pt, eqs. 11/22/26/31/34), performance
(rho, eqs. 16-17; tan transform, eq. 19), backstepping (controller, eqs. 20-35), observer
(eqs. 9-15), chain and disturbance (the Sec. 4.1 plant), loop (the sampled-data closed loop).
Pure Python (math only): FMUs that bundle it need no third-party package.
"""
