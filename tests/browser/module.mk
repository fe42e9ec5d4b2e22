# tests/browser/: the web page in headless Chromium (Debian's chromium,
# driven by playwright-core from npm; deploy/debian-packages-browser.txt).
# Include from the top Makefile:  -include tests/browser/module.mk
#
#   make browser-test   installs tests/browser/node_modules from the lock file
#                       (npm ci) when missing, starts the daemon on 127.0.0.1
#                       and a free port, runs tests/browser/test_page.js;
#                       screenshots and the print PDF in $(BUILD)/test-output/browser
BROWSER_DIR := tests/browser
BROWSER_STAMP := $(BROWSER_DIR)/node_modules/.package-lock.json

$(BROWSER_STAMP): $(BROWSER_DIR)/package.json $(BROWSER_DIR)/package-lock.json
	cd $(BROWSER_DIR) && npm ci --no-audit --no-fund --loglevel=error
	@touch $@

.PHONY: browser-test
browser-test: $(SERVER_BIN) $(BROWSER_STAMP)
	@GAITPREDICTD=$(abspath $(SERVER_BIN)) OUT=$(abspath $(BUILD))/test-output/browser \
	    tests/run_tests.sh $(BROWSER_DIR)/test_page.js

TEST_TARGETS += browser-test
