"""Regenerate docs/design_chart.png and docs/trade_deployer_dv.png (README, issue 14).

Run: PYTHONPATH=src python docs/make_optimize_figures.py  (about two minutes on 2 cores)
"""

from pathlib import Path

from safesep.studies.design.designchart import design_chart_data
from safesep.report.figures_sections import figure_design_chart
from safesep.mission.files import default_mission
from safesep.studies.design.optimize import optimize_design
from safesep.io.text.optimizetext import optimize_text
from safesep.report.figures_sections import figure_trade
from safesep.io.text.textout_studies import trade_text
from safesep.studies.design.trade import run_trade

HERE = Path(__file__).parent
SAMPLES, SEED = 50_000, 2015


def main():
    m = default_mission()
    r = optimize_design(m, samples=SAMPLES, seed=SEED)
    print(optimize_text(r))
    panels = [design_chart_data(m, r, size=30)]
    if r.best.k != m.aim.k:  # the paper's k beside the optimized one
        panels.append(design_chart_data(m, r, size=30, k=m.aim.k, p_m_s=m.montecarlo.p_m_s))
    figure_design_chart(panels, m.name).savefig(HERE / "design_chart.png", dpi=110, metadata={"Software": None})
    t = run_trade(m, "deployer.dv_m_s=0.3:2.0:18", samples=SAMPLES, seed=SEED, candidates=60)
    print(trade_text(t))
    figure_trade(t).savefig(HERE / "trade_deployer_dv.png", dpi=110, metadata={"Software": None})


if __name__ == "__main__":
    main()
