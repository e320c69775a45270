"""The figures of every experiment, looked up by name; each reads only metrics and traces,
so a saved result can be drawn again."""

from __future__ import annotations

from matplotlib.figure import Figure

from ..experiments.registry import ExperimentResult
from ..thesis import FIGURES as THESIS_FIGURES
from . import digital, faults, fine, gross
from . import identify as identification
from . import nonlinear as nonlinear_figures

__all__ = ["FIGURES", "figures_for", "captions_for", "CAPTIONS"]

#: Experiment name -> function of an ExperimentResult returning a list of figures.
FIGURES = {**gross.FIGURES, **fine.FIGURES, **digital.FIGURES, **nonlinear_figures.FIGURES,
           **faults.FIGURES, **identification.FIGURES}


def figures_for(result: ExperimentResult) -> list[Figure]:
    """The figures of a result (none for an experiment that draws none).

    Parameters
    ----------
    result : ExperimentResult
        A run's result, or one read back from its JSON (metrics and traces).

    Returns
    -------
    list of matplotlib.figure.Figure
    """
    draw = FIGURES.get(result.experiment)
    return [] if draw is None else list(draw(result))


#: Experiment name -> what each of its figures shows, in figure order. A figure drawn
#: once per trace (``{trace}``) repeats its one caption.
CAPTIONS: dict[str, tuple[str, ...]] = {
    "gross-design": (
        "Root locus of the rate loop against TG (position loop open): TG is where the "
        "hydraulic poles meet on the real axis.",
        "Root locus of the position loop against PG (rate loop closed at TG): PG gives the "
        "dominant pair the rule's damping; the rays are the damping window."),
    "gross-step": ("Step response to a 1.047 rad command, 0 to 0.5 s, exact and RK4: "
                   "command and position, rate, load pressure (the rig's supply pressure "
                   "dashed) and valve current.",),
    "gross-frequency": ("Closed-loop frequency response th/thc, 0.1 to 20 Hz: the model's "
                        "bandwidth and -90 deg frequency, beside the thesis's analysis and "
                        "the rig's oscilloscope measurement.",),
    "gross-strategies": ("Step responses of the four gross-motion strategies: position and "
                         "load pressure.",
                         "Closed-loop frequency responses of the strategies."),
    "tach-quality": ("Bandwidth, -90 deg frequency, lead zero wD and PG against the "
                     "tachometer's bandwidth wF, the loops re-designed at each wF; POPEYE's "
                     "10 Hz goal dashed.",),
    "contact-poles": ("Root locus against the direct force gain FG1, sensor in contact "
                      "(order 7): the rule's and the set's FG1 marked.",
                      "Root locus against the computer's force gain FG (order 9): the rule's "
                      "and the set's FG marked."),
    "collision-passive": ("Collision without force feedback at 0.25 rad/s ({trace}): "
                          "position, rate, contact force and load pressure.",),
    "collision-accommodation": ("Collision with force feedback (FG 0.0099, FG1 0.00167), "
                                "barrier at 0.05 rad, 0.25 rad/s ({trace}).",),
    "load-steady": ("A 50 lb load on the sensor, arm at rest in free space ({trace}): the "
                    "arm moves away at FG × F and stops when the load goes.",),
    "worn-collision": ("Collision with the worn-seal set at 0.0324 rad/s ({trace}).",),
    "worn-load": ("A steady load on the sensor with the worn-seal set ({trace}).",),
    "touch": ("Touching with a commanded force, the {trace} force law.",),
    "sensor-stiffness": ("Contact damping and resonance against the sensor's stiffness KC.",
                         "Collision peak force and IAE against KC.",
                         "The collision: {trace}."),
    "fg1-tradeoff": ("Contact damping, peak force and steady force against FG1.",
                     "The collision at {trace}."),
    "collision-safety": ("Contact force when the computer fails during a collision: the "
                         "command frozen (top) and the force reading lost (bottom).",),
    "rig-collision": ("Collision on the digital rig, FEEL in the loop at 2000 updates/s "
                      "({trace}): force, command and arm angle.",),
    "rig-load": ("A steady load on the digital rig ({trace}): the rate the arm moves at.",),
    "limit-cycle-map": ("Limit cycles against commanded rate and FG, FEEL in the loop; the "
                        "2-LSB rule dashed; the thesis's calibration runs A-E marked "
                        "(X: limit cycle observed on the rig).",),
    "amplitude-response": ("Bandwidth and -90 deg frequency of th/thc against command "
                           "amplitude, nonlinear plant; the linear model dashed, the rig's "
                           "oscilloscope values dotted (a comparison, not a target).",
                           "First-harmonic gain and phase of th/thc per amplitude; the "
                           "linear model dashed."),
    "nonlinear-effects": ("The passive collision (0.25 rad/s) held at the pressure limit, "
                          "one curve per effect.",
                          "The worn-seal set as printed (zH 0.9) in contact at 0.0324 "
                          "rad/s, one curve per effect."),
    "update-rate-stability": ("The largest stable FG against the computer's update rate: "
                              "continuous, sampled-data and digital models.",),
    "software-loop-stability": ("All loops in software (FEEL2): the largest stable multiple "
                                "of PG and of TG against the update rate, by sampled-data "
                                "analysis and through the engine, the analog loops' dotted "
                                "(top); the bandwidth against the update rate, the analog "
                                "loops' dotted, and the rate from which it matches them "
                                "(bottom).",),
    "fault-campaign": ("A fault that ends unsafe without protection ({trace}): contact force "
                       "unprotected and protected, with the sensor's rating and the force "
                       "limit; the unprotected run's rate and valve current.",),
    "hydraulic-impulse": ("The thesis's impulse test: tachometer record of a valve-current "
                          "pulse, the least-squares fit and its residual.",
                          "The closed-loop bandwidth the model predicts when the strip "
                          "chart's decrement or period is misread."),
    "rig-frequency-fit": ("Bandwidth and -90 deg frequency as each candidate parameter moves "
                          "alone; the rig's 5.2 Hz and 4.5 Hz dashed, each fit marked.",),
}


def captions_for(result: ExperimentResult, count: int | None = None) -> list[str]:
    """The captions of a result's figures: the thesis's figure number, then what it shows.

    Parameters
    ----------
    result : ExperimentResult
    count : int, optional
        How many figures there are (default: as many as :func:`figures_for` draws).

    Returns
    -------
    list of str
        One per figure; "Fig 3-10 (thesis). ..." where the figure re-creates one of the
        thesis's, "Beyond the thesis. ..." otherwise.
    """
    if count is None:
        count = len(figures_for(result))
    texts = CAPTIONS.get(result.experiment, ())
    numbers = THESIS_FIGURES.get(result.experiment, ())
    traces = list(result.traces)
    fixed = [t for t in texts if "{trace}" not in t]
    out = []
    for i in range(count):
        if i < len(fixed) and (i < len(texts) and "{trace}" not in texts[i]):
            text = texts[i]
        else:
            template = next((t for t in texts if "{trace}" in t), "")
            k = i - len(fixed)
            name = traces[k] if 0 <= k < len(traces) else ""
            if len(traces) == 1:
                template = template.replace(" ({trace})", "")
            text = template.format(trace=name.replace("_", " ")) if template else ""
        number = numbers[i] if i < len(numbers) else (numbers[-1] if numbers and
                                                      len(fixed) == 0 else None)
        prefix = f"{number} (thesis)." if number else "Beyond the thesis."
        out.append(f"{prefix} {text}".strip())
    return out
