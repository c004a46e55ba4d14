"""
The paper's method against nls, with intervals
==============================================

Method "paper" follows eq. 17-26; method "nls" fits tau_d, F_q and A_f jointly to eq. 15
and says what the design does not determine. Both get parametric-bootstrap intervals
(few replicates here, to keep the page quick: use 200 for a paper).

The paper's F_q and A_f follow from the stimulus design alone (eq. 22 crosses zero at
sum(f^2)/sum(f) whatever the phases), so their intervals have no width: the printed
basis says "design". Method nls estimates them from the phases.
"""
import pllsway
from pllsway.study.synth import SubjectSpec, TrialSpec

true = pllsway.PLLModel(tau_d_s=0.25, f_q_hz=0.62, A_q_mm=0.8, phi_q_rad=0.0, tau_f_s=0.2,
                        A_f=4.0, g=(1.0, 0.4, 0.0))
spec = SubjectSpec(subject="X", model=true, noise_sd_mm=0.6, noise_peaks_hz=(0.62,),
                   trials=tuple(TrialSpec(f, a) for f, a in
                                ((0.45, 1.5), (0.55, 1.0), (0.62, 0.5), (0.7, 1.0),
                                 (0.8, 1.5))))
data, truth = pllsway.synthesize_subject(spec, 100.0, seed=3)

# %%
# Both methods on the same subject; each value with its interval, then the paper's basis
# and the truth the subject was made from:
paper = pllsway.fit_subject(data, method="paper", replicates=30)
nls = pllsway.fit_subject(data, method="nls", replicates=30, refine=False)
for name, f in (("paper", paper), ("nls", nls)):
    iv = f.intervals
    print(name, {k: (round(v, 3) if v else v, tuple(round(x, 3) for x in iv.get(k, ())))
                 for k, v in f.parameters.items() if k in ("tau_d_s", "f_q_hz", "A_f")})
print("paper basis:", {k: paper.record["basis"][k] for k in ("tau_d_s", "f_q_hz", "A_f")})
print("truth", {k: getattr(true, k) for k in ("tau_d_s", "f_q_hz", "A_f")})
fig = nls.plot_phase()
