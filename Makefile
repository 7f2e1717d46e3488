# Thin wrapper over scripts/dev, which installs missing build dependencies first.
.PHONY: deps run test bench
deps run test bench:
	scripts/dev $@
