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
# Both methods on the same subject: the truth the subject was made from, then each method's
# value with its 95 % interval and its basis (what determined it). The paper's tau_d
# interval can exclude its estimate: the chain is biased, and the bootstrap shows it.
paper = pllsway.fit_subject(data, method="paper", replicates=30)
nls = pllsway.fit_subject(data, method="nls", replicates=30, refine=False)
for key in ("tau_d_s", "f_q_hz", "A_f"):
    print(f"{key:8} truth {getattr(true, key):<6g}", *(
        f"{name} {f.parameters[key]:.3g} [{f.intervals[key][0]:.3g}, {f.intervals[key][1]:.3g}]"
        f" ({f.record['basis'][key]})" for name, f in (("paper", paper), ("nls", nls))),
        sep="   ")
fig = nls.plot_phase()
