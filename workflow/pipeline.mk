# SPDX-License-Identifier: GPL-2.0-or-later
# The validation pipeline of one scene (included by the top-level Makefile):
#   make validate SCENE=name     (make demo = make validate SCENE=demo)
# Stages are file targets, each written atomically by its command (tmp name + rename), so an
# interrupted pipeline resumes at the first missing output; the DEM stage itself resumes from
# its last checkpoint (`wetshear dem run --resume`).  Each stage's wall time goes to
# $(RUN)/timings/STAGE.json and into the report.  docs/workflow.md describes every stage.
RUNS_ROOT   ?= $(or $(WETSHEAR_RUNS),runs)
# every command of the recipes takes its runs root from WETSHEAR_RUNS (workflow/layout.py runs_root):
# make's RUNS_ROOT is that root, or `make validate RUNS_ROOT=x` would run the DEM into runs/ and the rest into x
export WETSHEAR_RUNS := $(abspath $(RUNS_ROOT))
comma       := ,
# The make variables that reach shell recipes are checked here, once, on their unexpanded text
# and with make's own text functions (no shell sees them first): scene names against the CLI's
# rule (workflow/layout.py NAME_PATTERN: letters, digits, '_', '.', '-', not starting with '.'),
# NP a rank count or auto, RUNS_ROOT a path and the *_FLAGS options free of shell metacharacters.
# A value that fails stops make with one line before anything runs (tests/workflow/test_pipeline.py).
_ALNUM := A B C D E F G H I J K L M N O P Q R S T U V W X Y Z a b c d e f g h i j k l m n o p q r s t u v w x y z \
          0 1 2 3 4 5 6 7 8 9
# $(call _drop,CHARS,TEXT): TEXT without the characters of the list CHARS
_drop = $(if $(1),$(call _drop,$(wordlist 2,$(words $(1)),$(1)),$(subst $(firstword $(1)),,$(2))),$(2))
# $(call _unsafe,VAR,CHARS): what is left of VAR's text (unexpanded, when a user set it) after the
# alphanumerics and CHARS
_text = $(if $(filter command line environment environment override override,$(origin $(1))),$(value $(1)),$($(1)))
_unsafe = $(strip $(call _drop,$(_ALNUM) $(2),$(call _text,$(1))))
_name_ok = $(and $(if $(call _unsafe,$(1),_ . -),,ok),$(filter 1,$(words $(call _text,$(1)))),$(if $(filter .%,$(call _text,$(1))),,ok))
ifneq ($(origin SCENE),undefined)
ifeq ($(call _name_ok,SCENE),)
$(error SCENE '$(value SCENE)': must be one scene name of letters, digits, '_', '.', '-', not starting with '.')
endif
endif
ifneq ($(call _unsafe,NP,),)
$(error NP '$(value NP)': must be a number of MPI ranks or auto)
endif
$(foreach v,RUNS_ROOT WETSHEAR_RUNS,$(if $(call _unsafe,$(v),_ . - / ~ +),$(error $(v) '$(call _text,$(v))': a path of letters, digits and _ . - / ~ + only)))
$(foreach v,CG_FLAGS CAL_FLAGS STUDY_FLAGS DEM_SIZES REF_SCENE REPORT_WINDOW DEM_SETTINGS,$(if $(call _unsafe,$(v),_ . - / = : $(comma)),$(error $(v) '$(call _text,$(v))': letters, digits, spaces and _ . - / = : $(comma) only)))

RUN         := $(RUNS_ROOT)/$(SCENE)
WETSHEAR    := $(PY) -m workflow.cli
STUDY_FLAGS ?=
# The calibration that forecasts the run, where a measured forecast trade supports it (docs/workflow.md,
# "How much DEM is enough"): paper72's first 20 s forecast x_c better than its whole run on both seeds
# and cross-seed (validation/paper72/forecast.json); on the demo cell the two forecast alike.
CAL_FLAGS_paper72 := --calibrate-until 20
CAL_FLAGS_paper72_poly := --calibrate-until 20     # paper72's analysis, for the comparison of the two beds
CAL_FLAGS   ?= $(CAL_FLAGS_$(SCENE))
CG_FLAGS    ?=

# $(call timed,STAGE,COMMAND): run COMMAND, record its wall time (atomically) on success.
define timed
@mkdir -p '$(RUN)'/timings
@s=$$(date +%s.%N); $(2) && e=$$(date +%s.%N) && \
  printf '{"wall_s": %s}\n' "$$(awk "BEGIN{print $$e - $$s}")" > '$(RUN)'/timings/.$(1).tmp && \
  mv -f '$(RUN)'/timings/.$(1).tmp '$(RUN)'/timings/$(1).json
endef

.PHONY: validate validate-check dem cg fit calibrate continuum study variants report
validate: validate-check $(RUN)/report/index.html
	@echo "validate $(SCENE): $(RUN)/report/index.html"

# one target per stage, named like its `wetshear` command: `make STAGE SCENE=name` brings the
# run up to that stage (docs/workflow.md, the stage table)
dem:       validate-check $(RUN)/dem/complete.json
cg:        validate-check $(RUN)/cg/fields.h5
fit:       validate-check $(RUN)/cg/fit.json
calibrate: validate-check $(RUN)/calibrate/calibration.json
continuum: validate-check $(RUN)/continuum/calibrated.h5
study:     validate-check $(RUN)/continuum/study.json
variants:  validate-check $(RUN)/continuum/variants.json
report:    validate-check $(RUN)/report/index.html

# fail early, with one line, on a scene name that is neither a scene file nor an existing run
validate-check:
	@test -n "$(SCENE)" || { echo "validate: error: give SCENE=name"; exit 2; }
	@test -f 'dem_inputs/scenes/$(SCENE).toml' -o -f '$(RUN)/dem/complete.json' || \
	  { echo "validate: error: unknown scene '$(SCENE)': no dem_inputs/scenes/$(SCENE).toml" \
	    "(scenes: $$(ls dem_inputs/scenes/ 2>/dev/null | sed -n 's/\.toml$$//p' | tr '\n' ' '))"; exit 2; }

$(RUN)/dem/complete.json:
	$(call timed,dem,$(WETSHEAR) dem run '$(SCENE)' --np $(NP) --resume)

$(RUN)/cg/fields.h5: $(RUN)/dem/complete.json
	$(call timed,cg,$(WETSHEAR) cg '$(RUN)' $(CG_FLAGS))

$(RUN)/cg/fit.json: $(RUN)/cg/fields.h5
	$(call timed,fit,$(WETSHEAR) fit '$(RUN)')

$(RUN)/calibrate/calibration.json: $(RUN)/cg/fit.json
	$(call timed,calibrate,$(WETSHEAR) calibrate '$(RUN)' $(CAL_FLAGS))

$(RUN)/continuum/calibrated.h5: $(RUN)/calibrate/calibration.json
	$(call timed,continuum,$(WETSHEAR) continuum '$(RUN)')

# Further DEM sizes of the scene, scored as DEM tiers by the study (each gets its own dem, cg and
# fit stages under $(RUNS_ROOT)/NAME; their wall times land in this run's timings as dem_NAME, ...).
# Default per scene below; `make validate SCENE=x DEM_SIZES="a b"` overrides, DEM_SIZES= none.
SIZES_demo  := demo_ly4
DEM_SIZES   ?= $(SIZES_$(SCENE))
SIZE_FITS   := $(foreach s,$(DEM_SIZES),$(RUNS_ROOT)/$(s)/cg/fit.json)
empty       :=
space       := $(empty) $(empty)
DEM_RUNS_FLAG := $(if $(strip $(DEM_SIZES)),--dem-runs $(subst $(space),$(comma),$(strip $(DEM_SIZES))))

# finished stages of the other sizes are results, not intermediates: make must never delete them
.PRECIOUS: $(RUNS_ROOT)/%/dem/complete.json $(RUNS_ROOT)/%/cg/fields.h5 $(RUNS_ROOT)/%/cg/fit.json

$(RUNS_ROOT)/%/dem/complete.json:
	$(call timed,dem_$*,$(WETSHEAR) dem run '$*' --np $(NP) --resume)

$(RUNS_ROOT)/%/cg/fields.h5: $(RUNS_ROOT)/%/dem/complete.json
	$(call timed,cg_$*,$(WETSHEAR) cg '$(RUNS_ROOT)/$*' $(CG_FLAGS))

$(RUNS_ROOT)/%/cg/fit.json: $(RUNS_ROOT)/%/cg/fields.h5
	$(call timed,fit_$*,$(WETSHEAR) fit '$(RUNS_ROOT)/$*')

# The DEM's own speed-accuracy trade (docs/scenes.md) goes into the study and its report when the
# measured table exists: `make validate SCENE=x DEM_SETTINGS=` leaves it out.
DEM_SETTINGS ?= validation/dem_settings/dem_settings.json
DEM_SETTINGS_FLAG := $(if $(wildcard $(DEM_SETTINGS)),--dem-settings $(DEM_SETTINGS))

$(RUN)/continuum/study.json: $(RUN)/continuum/calibrated.h5 $(SIZE_FITS)
	$(call timed,study,$(WETSHEAR) study '$(RUN)' $(DEM_RUNS_FLAG) $(DEM_SETTINGS_FLAG) $(STUDY_FLAGS))

$(RUN)/continuum/variants.json: $(RUN)/continuum/calibrated.h5
	$(call timed,variants,$(WETSHEAR) variants '$(RUN)')

$(RUN)/report/index.html: $(RUN)/continuum/study.json $(RUN)/continuum/variants.json
	$(call timed,report,$(WETSHEAR) report '$(RUN)')

# The report as a browser shows it: `make check-report SCENE=name` renders $(RUN)/report/index.html
# in headless Chromium (Debian's `chromium`, installed here on first use, not by `make test`) into
# $(RUN)/report_check.png, for a person to look at.  REPORT_WINDOW = width,height in pixels.
REPORT_WINDOW ?= 1200,4000
.PHONY: check-report
check-report: validate-check
	@test -f '$(RUN)'/report/index.html || \
	  { echo "check-report: error: $(RUN)/report/index.html missing: run make report SCENE=$(SCENE)"; exit 2; }
	@dpkg -s chromium >/dev/null 2>&1 || { \
	  echo "apt: installing chromium"; SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq chromium; }
	@chromium --headless --no-sandbox --disable-gpu --hide-scrollbars --window-size=$(REPORT_WINDOW) \
	  --screenshot='$(abspath $(RUN))/report_check.png' 'file://$(abspath $(RUN))/report/index.html' 2>/dev/null
	@echo "check-report: $(RUN)/report_check.png (window $(REPORT_WINDOW))"
