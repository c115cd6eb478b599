//! The one-line message under the status line: what the last key did, or why it did nothing.

/// A message: information, or an error (shown in red).
#[derive(Debug, Clone, PartialEq)]
pub struct Message {
    pub text: String,
    pub error: bool,
}

/// The message line's content (none: the key hints are shown instead).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MessageLine(Option<Message>);

impl MessageLine {
    pub fn info(&mut self, text: impl Into<String>) {
        self.0 = Some(Message {
            text: text.into(),
            error: false,
        });
    }

    pub fn error(&mut self, text: impl Into<String>) {
        self.0 = Some(Message {
            text: text.into(),
            error: true,
        });
    }

    pub fn clear(&mut self) {
        self.0 = None;
    }

    pub fn get(&self) -> Option<&Message> {
        self.0.as_ref()
    }
}
