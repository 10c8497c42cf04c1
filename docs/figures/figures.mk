# The paper's figures drawn from a snailsim:// run of the built-in protocols (`make figures`), into docs/figures/,
# and the experiment bench. Included by the top-level Makefile. A fresh notebook each time, so its ids are known:
# experiments 1-4 are fig7, fig8, fig9-cosine, fig9-cosine-line; trials 1-2 are Fig. 7's, 3-5 Fig. 8's.
FIGURES := $(ROOT)/docs/figures
FIGURES_BUILD := $(BUILD)/figures
FIGURES_ENV := SNAILCTL_NOTEBOOK=$(FIGURES_BUILD)/notebook.sqlite MPLBACKEND=Agg

.PHONY: figures
figures: venv
	@rm -rf $(FIGURES_BUILD) && mkdir -p $(FIGURES_BUILD)
	@for p in fig7 fig8 fig9-cosine fig9-cosine-line; do \
	  $(FIGURES_ENV) $(SNAILCTL) experiment run $$p --port snailsim:// --measure never \
	    >>$(FIGURES_BUILD)/experiments.txt 2>&1 || { cat $(FIGURES_BUILD)/experiments.txt; exit 1; }; \
	done
	@$(FIGURES_ENV) $(SNAILCTL) plot schedule --phase T/2 --cycles 2 -o $(FIGURES)/schedule-cosine-line-half-period.png
	@$(FIGURES_ENV) $(SNAILCTL) plot polar --waveform cosine-line -o $(FIGURES)/fig6-polar-cosine-line.png
	@$(FIGURES_ENV) $(SNAILCTL) plot schedule --gait $(ROOT)/docs/gaits/fastest.csv --cycles 3 -o $(FIGURES)/schedule-fastest.png
	@$(FIGURES_ENV) $(SNAILCTL) plot schedule --phase T/2 --period 1.098 --amplitude 34.95 --cycles 2 \
	  -o $(FIGURES)/schedule-cosine-line-fastest.png
	@$(FIGURES_ENV) $(SNAILCTL) plot trajectory 1 -o $(FIGURES)/fig7b-cosine-quarter-period.png
	@$(FIGURES_ENV) $(SNAILCTL) plot trajectory 2 -o $(FIGURES)/fig7d-cosine-three-quarter-period.png
	@$(FIGURES_ENV) $(SNAILCTL) plot trajectory 3 -o $(FIGURES)/fig8b-cosine-line-half-period.png
	@$(FIGURES_ENV) $(SNAILCTL) plot trajectory 4 -o $(FIGURES)/fig8d-cosine-line-three-quarter-period.png
	@$(FIGURES_ENV) $(SNAILCTL) plot trajectory 5 -o $(FIGURES)/fig8f-cosine-line-period.png
	@$(FIGURES_ENV) $(SNAILCTL) plot sweep 3 -o $(FIGURES)/fig9a-cosine.png
	@$(FIGURES_ENV) $(SNAILCTL) plot sweep 4 -o $(FIGURES)/fig9b-cosine-line.png
	@echo "wrote $$(ls $(FIGURES)/*.png | wc -l) figures into docs/figures/ (notebook: $(FIGURES_BUILD)/notebook.sqlite)"

# What an experiment costs on each virtual board, and how close the boards come to the model (part of `make bench`).
.PHONY: bench-experiment
bench-experiment: firmware harness venv
	$(PY) $(ROOT)/bench/experiment_runs.py $(EMU_FIRMWARE_ELF)
