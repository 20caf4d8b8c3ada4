//! The `challenge` template on the starter kit's prompt files: the plan
//! built from each file (`RunPlan::from_prompt_file`) is sent through the
//! OpenAI-compatible client to the loopback server, and every request body
//! it receives carries the file's prompt byte for byte as the only message,
//! for every instance of all 7 files, under the file's identifiers.
//! (`tests/submit.rs` drives the same template through the binary.)

use eaiw::data::prompt_file::{PromptFile, file_name};
use eaiw::data::{EaiData, Pair};
use eaiw::llm::mock_server::MockServer;
use eaiw::run::RunPlan;
use eaiw::template::select::{CHALLENGE, Choice};
use std::sync::Arc;

mod common;
mod llm_common;

#[tokio::test(flavor = "multi_thread")]
async fn challenge_requests_carry_the_starter_kit_prompts_byte_for_byte() {
    let Some(dir) = common::require_shared("starter-kit/llm_prompts") else {
        return;
    };
    let data = EaiData::fetch_and_open().unwrap();
    let server = MockServer::start();
    let mut config = llm_common::config(&server);
    config.limits.concurrency = 16;
    let provider = llm_common::provider(config.clone());
    let mut compared = 0;
    let mut files = 0;
    for pair in Pair::all() {
        let path = dir.join(file_name(pair));
        if !path.exists() {
            continue;
        }
        files += 1;
        let file = PromptFile::read(&path, pair).unwrap();
        let plan = RunPlan::from_prompt_file(
            &data,
            pair,
            CHALLENGE,
            &Choice::Challenge,
            &config,
            &file,
            &[],
        )
        .unwrap();
        assert!(plan.render_failures.is_empty(), "{pair}");
        let ids: Vec<&str> = plan.items.iter().map(|i| i.output_id.as_str()).collect();
        let file_ids: Vec<&str> = file.entries.iter().map(|e| e.identifier.as_str()).collect();
        assert_eq!(
            ids, file_ids,
            "{pair}: the file's identifiers, in its order"
        );
        let before = server.recorded().len();
        let requests = plan.items.iter().map(|i| i.request.clone()).collect();
        let result = eaiw::llm::run_batch(
            Arc::clone(&provider),
            requests,
            tokio_util::sync::CancellationToken::new(),
            None,
        )
        .await;
        assert!(
            result.results.iter().all(|r| matches!(r, Some(Ok(_)))),
            "{pair}"
        );
        let mut sent: Vec<String> = server.recorded()[before..]
            .iter()
            .map(|r| {
                let messages = r.json()["messages"].as_array().unwrap().clone();
                assert_eq!(messages.len(), 1, "{pair}: one message per request");
                assert_eq!(messages[0]["role"], "user");
                messages[0]["content"].as_str().unwrap().to_string()
            })
            .collect();
        let mut prompts: Vec<&str> = file.entries.iter().map(|e| e.prompt.as_str()).collect();
        sent.sort();
        prompts.sort();
        assert_eq!(
            sent.len(),
            prompts.len(),
            "{pair}: one request per instance"
        );
        for (s, p) in sent.iter().zip(&prompts) {
            assert!(s == p, "{pair}: a request differs from the file's prompt");
        }
        compared += sent.len();
    }
    assert_eq!(files, 7);
    assert_eq!(compared, 4 * 100 + 342 + 342 + 338);
}
