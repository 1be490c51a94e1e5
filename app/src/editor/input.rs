//! The keyboard and the pointer: shortcuts, and the grouping of
//! everything done during one press of the pointer into one undo step.

use super::{AfterPrompt, Editor, PathAction, Prompt};
use egui::{Key, Modifiers};

impl Editor {
    /// Everything done during one press of the pointer (a drag of a slider,
    /// a node or a wire) undoes as one step.
    pub(super) fn pointer_grouping(&mut self, ctx: &egui::Context) {
        let down = ctx.input(|i| i.pointer.any_down());
        if down && !self.pointer_group_open {
            self.session.begin_group();
            self.pointer_group_open = true;
        } else if !down && self.pointer_group_open {
            self.session.end_group();
            self.pointer_group_open = false;
        }
    }

    pub(super) fn shortcuts(&mut self, ctx: &egui::Context) {
        if ctx.input(|i| i.viewport().close_requested()) && !self.quit {
            if self.is_dirty() {
                ctx.send_viewport_cmd(egui::ViewportCommand::CancelClose);
                self.panels.prompt = Some(Prompt::Unsaved(AfterPrompt::Quit));
            } else {
                self.session.clear_recovery();
                self.quit = true;
            }
        }
        let typing = ctx.egui_wants_keyboard_input();
        let cmd = |k: Key| ctx.input_mut(|i| i.consume_key(Modifiers::COMMAND, k));
        if cmd(Key::S)
            && let Err(e) = self.save()
        {
            self.set_status(e);
        }
        if cmd(Key::O) {
            self.panels.prompt = Some(Prompt::Path(PathAction::Open, String::new()));
        }
        if cmd(Key::N) {
            self.guarded(AfterPrompt::New);
        }
        if typing || self.panels.prompt.is_some() {
            return;
        }
        if ctx.input_mut(|i| i.consume_key(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z))
            || cmd(Key::Y)
        {
            self.redo();
        }
        if cmd(Key::Z) {
            self.undo();
        }
        if cmd(Key::G) {
            self.ask_make_function();
        }
        if cmd(Key::D) {
            let sel = self.view.selection.clone();
            self.duplicate(&sel);
        }
        let (copy, cut, paste) = ctx.input(|i| {
            let mut r = (false, false, None);
            for e in &i.events {
                match e {
                    egui::Event::Copy => r.0 = true,
                    egui::Event::Cut => r.1 = true,
                    egui::Event::Paste(t) => r.2 = Some(t.clone()),
                    _ => {}
                }
            }
            r
        });
        if (copy || cut)
            && let Some(text) = self.copy_selection()
        {
            ctx.copy_text(text);
            if cut {
                self.delete_selection();
            }
        }
        if let Some(t) = paste
            && let Err(e) = self.paste_text(&t)
        {
            self.set_status(e);
        }
        let plain = |k: Key| ctx.input_mut(|i| i.consume_key(Modifiers::NONE, k));
        if plain(Key::Delete) || plain(Key::X) || plain(Key::Backspace) {
            self.delete_selection();
        }
        if plain(Key::C) {
            self.comment_selection("comment");
        }
        if plain(Key::F) {
            let sel = self.view.selection.clone();
            self.frame_nodes(&sel);
        }
        if plain(Key::Home) {
            self.frame_nodes(&[]);
        }
        if plain(Key::Tab) {
            let at = ctx
                .input(|i| i.pointer.hover_pos())
                .unwrap_or(self.view.rect().center());
            self.view.palette = Some((at, String::new()));
        }
        if plain(Key::Escape) {
            self.view.palette = None;
        }
    }
}
