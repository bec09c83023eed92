# The two entry points of the README. Both install what is missing and build first.
.PHONY: demo test build deps clean

demo:  # make demo ARGS="rviz:=true seed:=3" passes roslaunch args
	bash scripts/demo.sh $(ARGS)

test:
	bash scripts/run_tests.sh

build:
	bash scripts/build.sh

deps:
	bash scripts/install_deps.sh

clean:
	rm -rf build_ws
